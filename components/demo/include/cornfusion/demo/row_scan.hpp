// An analytic 16-ring LiDAR scan of a corn row section: stalks as vertical cylinders on two row
// lines, flat ground. The interim input of the demo graph until the Embree field simulator
// (components/sim) replaces it; also a known-geometry source for runtime tests.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::demo {

struct RowScanParams {
  double row_spacing_m = 0.6;      ///< distance between the two rows the robot drives between
  double plant_spacing_m = 0.4;    ///< along each row
  double stalk_radius_m = 0.012;   ///< 2.4 cm stalks
  double stalk_height_m = 1.2;
  double lidar_height_m = 0.42;    ///< above the ground
  int rings = 16;                  ///< spread evenly over +-vertical_fov_deg / 2
  double vertical_fov_deg = 30.0;
  int points_per_ring = 900;       ///< per revolution (0.4 deg)
  double max_range_m = 10.0;
};

struct ScanPoint {
  Eigen::Vector3f p_lidar_m;  ///< in the LiDAR frame (x forward along the row, y left, z up)
  uint16_t ring = 0;          ///< 0 = lowest beam
  float intensity = 0.0f;     ///< 100 on stalks, 20 on the ground
  bool on_stalk = false;
};

/// Elevation of ring `r` in degrees. @pre 0 <= r < rings.
double ring_elevation_deg(const RowScanParams& params, int ring);

/// One revolution with the LiDAR at `robot_x_m` along the rows (rows at y = +-row_spacing/2, plants
/// at x = k * plant_spacing). Beams that hit nothing within max_range_m return no point.
/// @throws std::invalid_argument for non-positive spacings, radius, rings or points_per_ring.
std::vector<ScanPoint> scan_row(const RowScanParams& params, double robot_x_m);

/// What a frame of the demo shows.
struct ScanSummary {
  std::size_t points = 0;
  std::size_t stalk_points = 0;     ///< points above 5 cm over the ground plane
  double nearest_left_m = 0.0;      ///< forward distance of the nearest stalk point with y > 0 (0 = none)
  double nearest_right_m = 0.0;     ///< same for y < 0
  std::array<std::size_t, 32> per_ring{};
};

/// Summarises points given as x, y, z (LiDAR frame) and ring. Empty input gives zeros.
ScanSummary summarize_scan(const std::vector<Eigen::Vector3f>& points, const std::vector<uint16_t>& rings,
                           double lidar_height_m);

}  // namespace cornfusion::demo
