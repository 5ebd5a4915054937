#include "cornfusion/viz/birds_eye.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>

#include <opencv2/imgproc.hpp>

#include "cornfusion/viz/instances.hpp"
#include "cornfusion/viz/overlay.hpp"
#include "util.hpp"

namespace cornfusion::viz {
namespace {

constexpr const char* kFn = "birds_eye_view";
constexpr int kMaxSidePx = 8192;
constexpr double kEps = 1e-9;  // absorbs round-off in products like 0.1 * 30

void validate(const BevOptions& o) {
  const auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!nonneg(o.ahead_m) || !nonneg(o.behind_m) || !nonneg(o.left_m) || !nonneg(o.right_m)) {
    detail::fail(kFn, "ahead_m, behind_m, left_m and right_m must be finite and >= 0");
  }
  if (!std::isfinite(o.pixels_per_m) || o.pixels_per_m <= 0.0) detail::fail(kFn, "pixels_per_m must be > 0");
  if (!nonneg(o.grid_step_m)) detail::fail(kFn, "grid_step_m must be finite and >= 0");
  const double w = (o.left_m + o.right_m) * o.pixels_per_m, h = (o.ahead_m + o.behind_m) * o.pixels_per_m;
  if (w < 1.0 - kEps || h < 1.0 - kEps) detail::fail(kFn, "the range must be at least 1 px wide and high");
  if (w > kMaxSidePx || h > kMaxSidePx) {
    detail::fail(kFn, "image of " + std::to_string(w) + " x " + std::to_string(h) + " px exceeds " +
                          std::to_string(kMaxSidePx) + " px a side");
  }
  if (!(o.max_z_m > o.min_z_m) || !std::isfinite(o.max_z_m) || !std::isfinite(o.min_z_m)) {
    detail::fail(kFn, "need min_z_m < max_z_m, finite");
  }
  if (!(o.max_intensity > 0.0) || !std::isfinite(o.max_intensity)) detail::fail(kFn, "max_intensity must be > 0");
  if (o.point_radius_px < 0) detail::fail(kFn, "point_radius_px must be >= 0");
}

int to_pixel(double v) { return static_cast<int>(std::floor(std::clamp(v + kEps, -1e9, 1e9))); }

std::string grid_label(double value_m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g m", std::fabs(value_m) < 1e-9 ? 0.0 : value_m);
  return buf;
}

void draw_grid(cv::Mat& img, const BevOptions& o) {
  const double step = o.grid_step_m;
  const cv::Scalar minor(58, 58, 58), axis(115, 115, 115);
  const auto k_lo = [step](double lo) { return static_cast<long>(std::ceil(-lo / step - kEps)); };
  const auto k_hi = [step](double hi) { return static_cast<long>(std::floor(hi / step + kEps)); };
  for (long k = k_lo(o.behind_m); k <= k_hi(o.ahead_m); ++k) {  // lines of constant x: rows
    const int row = bev_pixel(o, static_cast<double>(k) * step, 0.0).y;
    cv::line(img, {0, row}, {img.cols - 1, row}, k == 0 ? axis : minor);
  }
  for (long k = k_lo(o.right_m); k <= k_hi(o.left_m); ++k) {  // lines of constant y: columns
    const int col = bev_pixel(o, 0.0, static_cast<double>(k) * step).x;
    cv::line(img, {col, 0}, {col, img.rows - 1}, k == 0 ? axis : minor);
  }
}

void draw_grid_labels(cv::Mat& img, const BevOptions& o) {
  const double step = o.grid_step_m, ppm = o.pixels_per_m;
  const long every = std::max(1L, static_cast<long>(std::ceil(40.0 / (step * ppm) - kEps)));
  TextStyle style;
  style.font_scale = 0.35;
  style.box_alpha = 0.55;
  style.padding_px = 2;
  style.color_bgr = cv::Scalar(220, 220, 220);
  const int text_h = text_box_size("0 m", style).height;
  const long x_lo = static_cast<long>(std::ceil(-o.behind_m / step - kEps));
  const long x_hi = static_cast<long>(std::floor(o.ahead_m / step + kEps));
  for (long k = x_lo; k <= x_hi; ++k) {  // x labels along the left edge, just above their line
    if (k % every != 0) continue;
    const int row = bev_pixel(o, static_cast<double>(k) * step, 0.0).y;
    if (row - text_h < 0 || row > img.rows - 2 * text_h) continue;  // off the top / clear of the y labels
    draw_text(img, grid_label(static_cast<double>(k) * step), {1, row - text_h}, style);
  }
  const long y_lo = static_cast<long>(std::ceil(-o.right_m / step - kEps));
  const long y_hi = static_cast<long>(std::floor(o.left_m / step + kEps));
  for (long k = y_lo; k <= y_hi; ++k) {  // y labels along the bottom edge, right of their line
    if (k % every != 0) continue;
    const int col = bev_pixel(o, 0.0, static_cast<double>(k) * step).x;
    const std::string text = grid_label(static_cast<double>(k) * step);
    if (col < 40 || col + text_box_size(text, style).width > img.cols) continue;  // clear of the x labels
    draw_text(img, text, {col + 1, img.rows - text_h}, style);
  }
}

void draw_marker(cv::Mat& img, const BevOptions& o) {
  const cv::Point c = bev_pixel(o, 0.0, 0.0);
  const int s = 8;
  const std::vector<cv::Point> tri{{c.x, c.y - s}, {c.x - s * 2 / 3, c.y + s / 2}, {c.x + s * 2 / 3, c.y + s / 2}};
  cv::fillConvexPoly(img, tri, cv::Scalar(255, 255, 255), cv::LINE_AA);
  cv::polylines(img, tri, true, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  img.at<cv::Vec3b>(std::clamp(c.y, 0, img.rows - 1), std::clamp(c.x, 0, img.cols - 1)) = cv::Vec3b(255, 255, 255);
}

}  // namespace

cv::Size bev_size(const BevOptions& options) {
  validate(options);
  const double ppm = options.pixels_per_m;
  return cv::Size(static_cast<int>(std::ceil((options.left_m + options.right_m) * ppm - kEps)),
                  static_cast<int>(std::ceil((options.ahead_m + options.behind_m) * ppm - kEps)));
}

cv::Point bev_pixel(const BevOptions& options, double x_m, double y_m) {
  const double ppm = options.pixels_per_m;
  return cv::Point(to_pixel((options.left_m - y_m) * ppm), to_pixel((options.ahead_m - x_m) * ppm));
}

cv::Mat birds_eye_view(ConstSpan<float> x_m, ConstSpan<float> y_m, ConstSpan<float> z_m,
                       const BevOptions& options, const BevValues& values) {
  const cv::Size size = bev_size(options);  // validates
  const std::size_t n = x_m.size;
  if (y_m.size != n || z_m.size != n) {
    detail::fail(kFn, "x_m, y_m, z_m have " + std::to_string(n) + ", " + std::to_string(y_m.size) + ", " +
                          std::to_string(z_m.size) + " values");
  }
  const auto check_values = [n](const char* name, std::size_t count, bool needed) {
    if ((needed || count != 0) && count != n) {
      detail::fail(kFn, std::string(name) + " has " + std::to_string(count) + " values for " + std::to_string(n) +
                            " points" + (needed && count == 0 ? " (needed by color_by)" : ""));
    }
  };
  check_values("intensity", values.intensity.size, options.color_by == BevColorBy::kIntensity && n > 0);
  check_values("label", values.label.size, options.color_by == BevColorBy::kLabel && n > 0);
  check_values("object_class", values.object_class.size, false);

  cv::Mat img(size, CV_8UC3, cv::Scalar(22, 22, 22));
  if (options.grid_step_m > 0.0) draw_grid(img, options);

  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&z_m](std::size_t a, std::size_t b) { return z_m[a] < z_m[b]; });
  const int r = options.point_radius_px;
  for (const std::size_t i : order) {
    const double x = static_cast<double>(x_m[i]), y = static_cast<double>(y_m[i]), z = static_cast<double>(z_m[i]);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
    const cv::Point p = bev_pixel(options, x, y);
    if (p.x < 0 || p.y < 0 || p.x >= size.width || p.y >= size.height) continue;
    cv::Vec3b color;
    switch (options.color_by) {
      case BevColorBy::kHeight:
        color = colormap_bgr(options.colormap, (z - options.min_z_m) / (options.max_z_m - options.min_z_m));
        break;
      case BevColorBy::kIntensity:
        color = colormap_bgr(options.colormap, static_cast<double>(values.intensity[i]) / options.max_intensity);
        break;
      case BevColorBy::kLabel: {
        const uint32_t label = values.label[i];
        const int cls = values.object_class.empty() ? kUnknownClass : values.object_class[i];
        color = label == 0 ? cv::Vec3b(128, 128, 128) : instance_color_bgr(static_cast<int32_t>(label), cls);
        break;
      }
    }
    for (int row = std::max(0, p.y - r); row <= std::min(size.height - 1, p.y + r); ++row) {
      cv::Vec3b* dst = img.ptr<cv::Vec3b>(row);
      for (int col = std::max(0, p.x - r); col <= std::min(size.width - 1, p.x + r); ++col) dst[col] = color;
    }
  }
  if (options.grid_step_m > 0.0 && options.grid_labels) draw_grid_labels(img, options);
  if (options.origin_marker) draw_marker(img, options);
  return img;
}

cv::Mat birds_eye_view(const std::vector<Eigen::Vector3f>& points_m, const BevOptions& options,
                       const BevValues& values) {
  std::vector<float> x(points_m.size()), y(points_m.size()), z(points_m.size());
  for (std::size_t i = 0; i < points_m.size(); ++i) {
    x[i] = points_m[i].x();
    y[i] = points_m[i].y();
    z[i] = points_m[i].z();
  }
  return birds_eye_view(x, y, z, options, values);
}

}  // namespace cornfusion::viz
