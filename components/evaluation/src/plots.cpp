#include "cornfusion/evaluation/plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace cornfusion::evaluation {

namespace {

constexpr int kWidth = 900, kHeight = 520;
constexpr int kMarginLeft = 80, kMarginRight = 30, kMarginTop = 50, kMarginBottom = 70;
const cv::Scalar kInk(40, 40, 40), kGrid(225, 225, 225), kWhite(255, 255, 255);

struct Axes {
  double x0, x1, y0, y1;
  int px(double x) const { return kMarginLeft + static_cast<int>(std::lround((x - x0) / (x1 - x0) * (kWidth - kMarginLeft - kMarginRight))); }
  int py(double y) const {
    return kHeight - kMarginBottom - static_cast<int>(std::lround((y - y0) / (y1 - y0) * (kHeight - kMarginTop - kMarginBottom)));
  }
};

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.5, int thickness = 1) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, kInk, thickness, cv::LINE_AA);
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, std::fabs(v) >= 10 || v == 0 ? "%.0f" : "%.2g", v);
  return buf;
}

/// A "nice" tick step for a span (1, 2 or 5 times a power of ten, 4-10 ticks).
double tick_step(double span) {
  const double raw = span / 6.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10 * p;
}

cv::Mat frame(const std::string& title, const std::string& y_label, const Axes& a) {
  cv::Mat img(kHeight, kWidth, CV_8UC3, kWhite);
  text(img, title, {kMarginLeft, 30}, 0.6, 1);
  const double step = tick_step(a.y1 - a.y0);
  for (double y = std::ceil(a.y0 / step) * step; y <= a.y1 + 1e-9; y += step) {
    cv::line(img, {kMarginLeft, a.py(y)}, {kWidth - kMarginRight, a.py(y)}, kGrid, 1);
    text(img, fmt(y), {kMarginLeft - 45, a.py(y) + 5}, 0.45);
  }
  cv::line(img, {kMarginLeft, kMarginTop}, {kMarginLeft, kHeight - kMarginBottom}, kInk, 1);
  cv::line(img, {kMarginLeft, kHeight - kMarginBottom}, {kWidth - kMarginRight, kHeight - kMarginBottom}, kInk, 1);
  // The y label, rotated: drawn on its own image and turned.
  cv::Mat label(24, 300, CV_8UC3, kWhite);
  text(label, y_label, {2, 17}, 0.5);
  cv::Mat turned;
  cv::rotate(label, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int y0 = std::max(0, (kHeight - turned.rows) / 2);
  turned.copyTo(img(cv::Rect(4, y0, turned.cols, std::min(turned.rows, kHeight - y0))));
  return img;
}

void legend(cv::Mat& img, const std::vector<std::string>& labels) {
  int x = kWidth - kMarginRight - 10;
  for (std::size_t k = labels.size(); k-- > 0;) {
    int base = 0;
    const cv::Size sz = cv::getTextSize(labels[k], cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, &base);
    x -= sz.width + 30;
    cv::rectangle(img, {x, 18}, {x + 14, 32}, series_colour(k), cv::FILLED);
    text(img, labels[k], {x + 20, 31});
  }
}

}  // namespace

cv::Scalar series_colour(std::size_t k) {
  static const cv::Scalar kPalette[] = {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148}};
  return kPalette[k % (sizeof kPalette / sizeof kPalette[0])];
}

cv::Mat bar_chart(const std::string& title, const std::vector<std::string>& categories,
                  const std::vector<BarSeries>& series, const std::string& y_label, double y_min, double y_max) {
  if (!(y_max > y_min)) throw std::invalid_argument("bar_chart: y_max must be > y_min");
  for (const BarSeries& s : series) {
    if (s.values.size() != categories.size()) throw std::invalid_argument("bar_chart: series '" + s.label + "' has " +
                                                                          std::to_string(s.values.size()) + " values for " +
                                                                          std::to_string(categories.size()) + " categories");
  }
  const Axes a{0.0, static_cast<double>(std::max<std::size_t>(categories.size(), 1)), y_min, y_max};
  cv::Mat img = frame(title, y_label, a);
  const double group_w = 0.8, bar_w = group_w / static_cast<double>(std::max<std::size_t>(series.size(), 1));
  const std::size_t label_every = std::max<std::size_t>(1, categories.size() / 24);
  for (std::size_t c = 0; c < categories.size(); ++c) {
    for (std::size_t k = 0; k < series.size(); ++k) {
      const double v = series[k].values[c];
      if (!std::isfinite(v)) continue;
      const double x = static_cast<double>(c) + 0.1 + bar_w * static_cast<double>(k);
      const double top = std::clamp(v, y_min, y_max);
      cv::rectangle(img, {a.px(x), a.py(top)}, {std::max(a.px(x + bar_w) - 1, a.px(x)), a.py(y_min)},
                    series_colour(k), cv::FILLED);
    }
    if (c % label_every == 0) text(img, categories[c], {a.px(static_cast<double>(c) + 0.2), kHeight - kMarginBottom + 20}, 0.42);
  }
  std::vector<std::string> labels;
  for (const BarSeries& s : series) labels.push_back(s.label);
  legend(img, labels);
  return img;
}

cv::Mat scatter_plot(const std::string& title, const std::vector<ScatterSeries>& series, const std::string& x_label,
                     const std::string& y_label) {
  double x1 = 0.0, y1 = 0.0;
  for (const ScatterSeries& s : series) {
    if (s.x.size() != s.y.size()) throw std::invalid_argument("scatter_plot: series '" + s.label + "' x and y differ");
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
        x1 = std::max(x1, s.x[i]);
        y1 = std::max(y1, s.y[i]);
      }
    }
  }
  const Axes a{0.0, x1 > 0 ? x1 * 1.05 : 1.0, 0.0, y1 > 0 ? y1 * 1.05 : 1.0};
  cv::Mat img = frame(title, y_label, a);
  const double step = tick_step(a.x1 - a.x0);
  for (double x = 0.0; x <= a.x1 + 1e-9; x += step) {
    cv::line(img, {a.px(x), kHeight - kMarginBottom}, {a.px(x), kHeight - kMarginBottom + 5}, kInk, 1);
    text(img, fmt(x), {a.px(x) - 8, kHeight - kMarginBottom + 22}, 0.45);
  }
  text(img, x_label, {kWidth / 2 - 80, kHeight - 20});
  for (std::size_t k = 0; k < series.size(); ++k) {
    const ScatterSeries& s = series[k];
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
        cv::circle(img, {a.px(s.x[i]), a.py(s.y[i])}, 2, series_colour(k), cv::FILLED, cv::LINE_AA);
      }
    }
  }
  std::vector<std::string> labels;
  for (const ScatterSeries& s : series) labels.push_back(s.label);
  legend(img, labels);
  return img;
}

std::vector<std::string> write_plots(const EvaluationResult& r, const std::string& out_dir) {
  std::filesystem::create_directories(out_dir);
  std::vector<std::string> written;
  const auto save = [&](const std::string& name, const cv::Mat& img) {
    const std::string path = out_dir + "/" + name;
    if (!cv::imwrite(path, img)) throw std::runtime_error("cannot write " + path);
    written.push_back(name);
  };
  const std::string group = r.group_name.empty() ? "group" : r.group_name;
  if (!r.icp.empty()) {
    std::set<int> groups;
    for (const IcpSeries& s : r.icp) {
      for (const auto& [g, c] : s.tally.groups()) groups.insert(g);
    }
    std::vector<std::string> cats;
    for (int g : groups) cats.push_back(std::to_string(g));
    std::vector<BarSeries> bars;
    for (const IcpSeries& s : r.icp) {
      BarSeries b{s.label, {}};
      for (int g : groups) b.values.push_back(s.tally.icp_pct(g));
      bars.push_back(b);
    }
    save("icp.png", bar_chart("Leaf ICP per " + group + " (" + r.scenario + ")", cats, bars, "ICP [%]", 0.0, 100.0));
  }
  if (!r.ranging.empty()) {
    std::vector<ScatterSeries> pts;
    for (const RangingSeries& s : r.ranging) {
      ScatterSeries p{s.label, {}, {}};
      for (const auto& [d, e] : s.errors_vs_distance) {
        p.x.push_back(100.0 * d);
        p.y.push_back(100.0 * std::fabs(e));
      }
      pts.push_back(p);
    }
    save("ranging_error.png", scatter_plot("Ranging error vs true distance (" + r.scenario + ")", pts,
                                           "true mean distance [cm]", "|error| of the mean distance [cm]"));
  }
  if (!r.stalks.empty()) {
    std::set<int> groups;
    for (const StalkSeries& s : r.stalks) {
      for (const auto& [g, c] : s.tally.groups()) groups.insert(g);
    }
    std::vector<std::string> cats;
    for (int g : groups) cats.push_back(std::to_string(g));
    std::vector<BarSeries> bars;
    for (const StalkSeries& s : r.stalks) {
      BarSeries b{s.label, {}};
      for (int g : groups) {
        const auto it = s.tally.groups().find(g);
        b.values.push_back(it == s.tally.groups().end() || it->second.frames == 0
                               ? std::nan("")
                               : 100.0 * static_cast<double>(it->second.clustered) / static_cast<double>(it->second.frames));
      }
      bars.push_back(b);
    }
    save("stalks.png", bar_chart("Stalks clustered as one per plant, per " + group + " (" + r.scenario + ")", cats, bars,
                                 "plant-frames clustered [%]", 0.0, 100.0));
  }
  return written;
}

}  // namespace cornfusion::evaluation
