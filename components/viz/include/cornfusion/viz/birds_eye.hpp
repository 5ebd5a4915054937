// A bird's-eye view of a point cloud: the ground plane of the sensor's (or robot's) frame seen from
// above, x forward drawn up, y left drawn left, with a metric grid and a marker at the origin.
//
// Pixel mapping (bev_pixel): column = floor((left_m - y) * ppm), row = floor((ahead_m - x) * ppm), so
// pixel (col, row) covers a square of 1 / ppm metres and the origin marker sits on pixel
// (floor(left_m ppm), floor(ahead_m ppm)); a point 1 m ahead lands exactly ppm rows above it when
// ppm and ahead_m * ppm are whole numbers. Points are in whatever frame the caller gives (x forward,
// y left, z up: lidar_link or base_link); z is used only for colour and drawing order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "cornfusion/viz/colormap.hpp"

namespace cornfusion::viz {

/// A read-only view of `size` contiguous values (std::span for C++17). Does not own; the data must
/// outlive the call it is passed to. Converts implicitly from std::vector.
template <typename T>
struct ConstSpan {
  const T* data = nullptr;
  std::size_t size = 0;
  ConstSpan() = default;
  ConstSpan(const T* data_in, std::size_t size_in) : data(data_in), size(size_in) {}
  ConstSpan(const std::vector<T>& v) : data(v.data()), size(v.size()) {}  // NOLINT: implicit on purpose
  bool empty() const { return size == 0; }
  const T& operator[](std::size_t i) const { return data[i]; }
};

enum class BevColorBy {
  kHeight,     ///< z in [min_z_m, max_z_m] through the colormap (clamped)
  kIntensity,  ///< intensity in [0, max_intensity] through the colormap (clamped)
  kLabel,      ///< instance_color_bgr(label, object_class or unknown); label 0 is drawn grey
};

struct BevOptions {
  double ahead_m = 10.0;      ///< visible range in +x (drawn up)
  double behind_m = 2.0;      ///< ... in -x
  double left_m = 5.0;        ///< ... in +y (drawn left)
  double right_m = 5.0;       ///< ... in -y
  double pixels_per_m = 50.0;
  double grid_step_m = 0.5;   ///< grid lines every step (axes brighter); 0 = no grid
  bool grid_labels = true;    ///< metre labels on the lines (thinned to >= 40 px apart)
  bool origin_marker = true;  ///< a triangle pointing along +x at the origin (drawn over the points)
  BevColorBy color_by = BevColorBy::kHeight;
  Colormap colormap = Colormap::kTurbo;
  double min_z_m = -0.2;      ///< kHeight: colour of the map's low end (in lidar_link the soil is below 0)
  double max_z_m = 2.5;       ///< kHeight: colour of the map's high end
  double max_intensity = 255.0;  ///< kIntensity: value of the map's high end
  int point_radius_px = 1;    ///< 0: one pixel per point; r: a filled (2r+1)^2 square
};

/// Optional per-point values, each empty or as long as the points.
struct BevValues {
  ConstSpan<float> intensity;        ///< for BevColorBy::kIntensity
  ConstSpan<uint32_t> label;         ///< for BevColorBy::kLabel (e.g. LidarScan::instance_id)
  ConstSpan<uint8_t> object_class;   ///< kLabel, optional: class-aware hues (0 soil, 1 leaf, 2 stalk)
};

/// Image size for `options`: ceil((left_m + right_m) ppm) x ceil((ahead_m + behind_m) ppm).
/// @throws std::invalid_argument as birds_eye_view() for bad options.
cv::Size bev_size(const BevOptions& options);

/// The pixel (column, row) that ground point (x_m, y_m) falls on (may lie outside the image).
cv::Point bev_pixel(const BevOptions& options, double x_m, double y_m);

/// Draws the points seen from above on a dark background: grid, then the points in ascending z (the
/// highest point of a pixel wins, as seen from above), then labels and the origin marker. Points
/// with a non-finite coordinate, and points outside the range, are skipped.
/// @return CV_8UC3, B, G, R, of bev_size(options). No points: the grid and marker alone.
/// @throws std::invalid_argument "birds_eye_view: ..." for x/y/z (or a given value array) of
///         different lengths, a missing array that color_by needs, negative ranges / step, zero
///         width or height, pixels_per_m <= 0, an image over 8192 px a side, max_z_m <= min_z_m,
///         max_intensity <= 0 or point_radius_px < 0.
cv::Mat birds_eye_view(ConstSpan<float> x_m, ConstSpan<float> y_m, ConstSpan<float> z_m,
                       const BevOptions& options = {}, const BevValues& values = {});

/// The same for points given as (x, y, z) vectors in metres.
cv::Mat birds_eye_view(const std::vector<Eigen::Vector3f>& points_m, const BevOptions& options = {},
                       const BevValues& values = {});

}  // namespace cornfusion::viz
