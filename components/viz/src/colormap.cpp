#include "cornfusion/viz/colormap.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "util.hpp"

namespace cornfusion::viz {
namespace {

using Table = std::array<cv::Vec3b, 256>;

Table make_table(int cv_colormap) {
  cv::Mat ramp(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(0, i) = static_cast<uint8_t>(i);
  cv::Mat colors;
  cv::applyColorMap(ramp, colors, cv_colormap);
  Table table;
  for (int i = 0; i < 256; ++i) table[static_cast<std::size_t>(i)] = colors.at<cv::Vec3b>(0, i);
  return table;
}

}  // namespace

cv::Vec3b colormap_bgr(Colormap map, double t) {
  static const Table turbo = make_table(cv::COLORMAP_TURBO);
  static const Table viridis = make_table(cv::COLORMAP_VIRIDIS);
  const double clamped = std::isnan(t) ? 0.0 : std::clamp(t, 0.0, 1.0);
  const auto index = static_cast<std::size_t>(std::lround(clamped * 255.0));
  return (map == Colormap::kViridis ? viridis : turbo)[index];
}

namespace detail {

cv::Vec3b hsv_to_bgr(double hue_deg, double saturation, double value) {
  double h = std::fmod(hue_deg, 360.0);
  if (h < 0.0) h += 360.0;
  const double s = std::clamp(saturation, 0.0, 1.0);
  const double v = std::clamp(value, 0.0, 1.0);
  const double c = v * s;
  const double hp = h / 60.0;
  const double x = c * (1.0 - std::fabs(std::fmod(hp, 2.0) - 1.0));
  double r = 0.0, g = 0.0, b = 0.0;
  if (hp < 1.0) {
    r = c, g = x;
  } else if (hp < 2.0) {
    r = x, g = c;
  } else if (hp < 3.0) {
    g = c, b = x;
  } else if (hp < 4.0) {
    g = x, b = c;
  } else if (hp < 5.0) {
    r = x, b = c;
  } else {
    r = c, b = x;
  }
  const double m = v - c;
  const auto to8 = [m](double channel) { return cv::saturate_cast<uint8_t>(255.0 * (channel + m)); };
  return cv::Vec3b(to8(b), to8(g), to8(r));
}

}  // namespace detail
}  // namespace cornfusion::viz
