#include "cornfusion/viz/depth.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "util.hpp"

namespace cornfusion::viz {
namespace {

constexpr const char* kFn = "depth_to_color";

/// The largest "nice" spacing (1, 2 or 5 times a power of ten) not above range_m / (count - 1).
double nice_step(double range_m, int count) {
  const double raw = range_m / std::max(1, count - 1);
  const double decade = std::pow(10.0, std::floor(std::log10(raw) + 1e-9));
  for (double m : {5.0, 2.0, 1.0}) {
    if (m * decade <= raw * 1.001) return m * decade;
  }
  return decade;
}

/// The next nice spacing above `step` (1 -> 2 -> 5 -> 10).
double next_nice_step(double step) {
  const double decade = std::pow(10.0, std::floor(std::log10(step) + 1e-9));
  const double m = step / decade;
  return (m < 1.5 ? 2.0 : m < 3.5 ? 5.0 : 10.0) * decade;
}

/// Decimals (0 to 2) that print `value` exactly, or 2.
int decimals_of(double value) {
  for (int d = 0; d < 2; ++d) {
    const double scaled = value * std::pow(10.0, d);
    if (std::fabs(scaled - std::round(scaled)) < 1e-6 * std::max(1.0, std::fabs(scaled))) return d;
  }
  return 2;
}

/// The colour bar, max_m at the top, labelled at both ends and at round values between (multiples of
/// a nice step, about legend_ticks labels in all, fewer where the strip is short).
void draw_legend(cv::Mat& strip, double min_m, double max_m, const DepthColorOptions& options) {
  strip.setTo(cv::Scalar(40, 40, 40));
  const int margin_px = 6;
  const int bar_x = 3, bar_w = 12;
  const int top = margin_px, bottom = strip.rows - 1 - margin_px;
  if (bottom <= top) return;
  for (int row = top; row <= bottom; ++row) {
    double t = static_cast<double>(bottom - row) / (bottom - top);
    if (options.reverse) t = 1.0 - t;
    const cv::Vec3b c = colormap_bgr(options.colormap, t);
    cv::line(strip, {bar_x, row}, {bar_x + bar_w - 1, row}, cv::Scalar(c[0], c[1], c[2]));
  }
  const double font_scale = 0.35;
  int baseline = 0;
  const cv::Size text = cv::getTextSize("0", cv::FONT_HERSHEY_SIMPLEX, font_scale, 1, &baseline);
  const int min_gap_px = 2 * text.height + 2;  // between label centres
  const int max_labels = std::max(2, (bottom - top) / min_gap_px + 1);
  const int labels = std::min(options.legend_ticks, max_labels);
  const double range_m = max_m - min_m;
  const double px_per_m = (bottom - top) / range_m;
  std::vector<double> values{min_m, max_m};
  double step_m = nice_step(range_m, labels);
  while (step_m * px_per_m < min_gap_px) step_m = next_nice_step(step_m);
  if (labels > 2) {
    for (double k = std::ceil(min_m / step_m); k * step_m < max_m; k += 1.0) {
      const double v = k * step_m;
      if ((v - min_m) * px_per_m >= min_gap_px && (max_m - v) * px_per_m >= min_gap_px) values.push_back(v);
    }
  }
  const int decimals = std::max({decimals_of(min_m), decimals_of(max_m), labels > 2 ? decimals_of(step_m) : 0});
  for (const double value_m : values) {
    const int row = static_cast<int>(std::lround(bottom - (value_m - min_m) * px_per_m));
    cv::line(strip, {bar_x + bar_w, row}, {bar_x + bar_w + 3, row}, cv::Scalar(230, 230, 230));
    char label[32];
    std::snprintf(label, sizeof label, "%.*f m", decimals, value_m);
    const int text_row = std::clamp(row + text.height / 2, text.height + 1, strip.rows - 2);
    cv::putText(strip, label, {bar_x + bar_w + 6, text_row}, cv::FONT_HERSHEY_SIMPLEX, font_scale,
                cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  }
}

}  // namespace

cv::Mat depth_to_color(const cv::Mat& depth, double min_m, double max_m, const DepthColorOptions& options) {
  if (depth.empty()) return cv::Mat();
  if (depth.type() != CV_16UC1 && depth.type() != CV_32FC1) {
    detail::fail(kFn, "depth must be CV_16UC1 (mm) or CV_32FC1 (m), got " + detail::type_name(depth.type()));
  }
  if (!std::isfinite(min_m) || !std::isfinite(max_m) || min_m < 0.0 || max_m <= min_m) {
    detail::fail(kFn, "need 0 <= min_m < max_m, finite, got min_m " + std::to_string(min_m) + ", max_m " +
                          std::to_string(max_m));
  }
  if (options.legend && options.legend_width_px < 24) detail::fail(kFn, "legend_width_px must be >= 24");
  if (options.legend && options.legend_ticks < 2) detail::fail(kFn, "legend_ticks must be >= 2");

  const int legend_w = options.legend ? options.legend_width_px : 0;
  cv::Mat out(depth.rows, depth.cols + legend_w, CV_8UC3, cv::Scalar(0, 0, 0));
  // 256-entry table once, then one lookup per pixel.
  cv::Vec3b table[256];
  for (int i = 0; i < 256; ++i) {
    const double t = i / 255.0;
    table[i] = colormap_bgr(options.colormap, options.reverse ? 1.0 - t : t);
  }
  const double scale = 255.0 / (max_m - min_m);
  const auto index_of = [&](double d_m) {
    return static_cast<int>(std::lround(std::clamp((d_m - min_m) * scale, 0.0, 255.0)));
  };
  const bool mm = depth.type() == CV_16UC1;
  for (int r = 0; r < depth.rows; ++r) {
    cv::Vec3b* dst = out.ptr<cv::Vec3b>(r);
    if (mm) {
      const uint16_t* src = depth.ptr<uint16_t>(r);
      for (int c = 0; c < depth.cols; ++c) {
        if (src[c] != 0) dst[c] = table[index_of(src[c] * 0.001)];
      }
    } else {
      const float* src = depth.ptr<float>(r);
      for (int c = 0; c < depth.cols; ++c) {
        const float d = src[c];
        if (std::isfinite(d) && d > 0.0f) dst[c] = table[index_of(static_cast<double>(d))];
      }
    }
  }
  if (options.legend) {
    cv::Mat strip = out.colRange(depth.cols, out.cols);
    draw_legend(strip, min_m, max_m, options);
  }
  return out;
}

}  // namespace cornfusion::viz
