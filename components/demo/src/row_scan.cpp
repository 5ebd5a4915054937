#include "cornfusion/demo/row_scan.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace cornfusion::demo {
namespace {
constexpr double kPi = 3.14159265358979323846;
}

double ring_elevation_deg(const RowScanParams& params, int ring) {
  if (params.rings == 1) return 0.0;
  return -params.vertical_fov_deg / 2.0 + params.vertical_fov_deg * ring / (params.rings - 1);
}

std::vector<ScanPoint> scan_row(const RowScanParams& params, double robot_x_m) {
  if (!(params.row_spacing_m > 0 && params.plant_spacing_m > 0 && params.stalk_radius_m > 0 && params.rings > 0 &&
        params.points_per_ring > 0 && params.max_range_m > 0)) {
    throw std::invalid_argument("scan_row: spacings, radius, rings, points_per_ring and max_range_m must be > 0");
  }
  std::vector<ScanPoint> out;
  const double half_row = params.row_spacing_m / 2.0;
  // Plants within range along x, relative to the robot.
  const int k0 = static_cast<int>(std::floor((robot_x_m - params.max_range_m) / params.plant_spacing_m));
  const int k1 = static_cast<int>(std::ceil((robot_x_m + params.max_range_m) / params.plant_spacing_m));
  for (int ring = 0; ring < params.rings; ++ring) {
    const double el = ring_elevation_deg(params, ring) * kPi / 180.0;
    const double ce = std::cos(el), se = std::sin(el);
    for (int i = 0; i < params.points_per_ring; ++i) {
      const double az = 2.0 * kPi * i / params.points_per_ring;
      const double dx = ce * std::cos(az), dy = ce * std::sin(az), dz = se;
      double best = params.max_range_m;
      bool stalk = false;
      if (dz < 0) {  // ground plane z = -lidar_height
        const double t = -params.lidar_height_m / dz;
        if (t < best) best = t;
      }
      // Vertical cylinders: solve |(p + t d)_xy - c| = r in the xy plane.
      const double a = dx * dx + dy * dy;
      if (a > 1e-12) {
        for (int side = -1; side <= 1; side += 2) {
          for (int k = k0; k <= k1; ++k) {
            const double cx = k * params.plant_spacing_m - robot_x_m, cy = side * half_row;
            const double b = -2.0 * (dx * cx + dy * cy);
            const double c = cx * cx + cy * cy - params.stalk_radius_m * params.stalk_radius_m;
            const double disc = b * b - 4 * a * c;
            if (disc < 0) continue;
            const double t = (-b - std::sqrt(disc)) / (2 * a);
            const double z = t * dz;
            if (t > 0 && t < best && z > -params.lidar_height_m && z < params.stalk_height_m - params.lidar_height_m) {
              best = t;
              stalk = true;
            }
          }
        }
      }
      if (best >= params.max_range_m) continue;
      ScanPoint p;
      p.p_lidar_m = Eigen::Vector3f(static_cast<float>(best * dx), static_cast<float>(best * dy), static_cast<float>(best * dz));
      p.ring = static_cast<uint16_t>(ring);
      p.on_stalk = stalk;
      p.intensity = stalk ? 100.0f : 20.0f;
      out.push_back(p);
    }
  }
  return out;
}

ScanSummary summarize_scan(const std::vector<Eigen::Vector3f>& points, const std::vector<uint16_t>& rings,
                           double lidar_height_m) {
  ScanSummary s;
  s.points = points.size();
  double left = std::numeric_limits<double>::infinity(), right = left;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    if (i < rings.size() && rings[i] < s.per_ring.size()) ++s.per_ring[rings[i]];
    if (static_cast<double>(p.z()) + lidar_height_m < 0.05 || p.x() <= 0.0f) continue;
    ++s.stalk_points;
    if (p.y() > 0) left = std::min(left, static_cast<double>(p.x()));
    else right = std::min(right, static_cast<double>(p.x()));
  }
  s.nearest_left_m = std::isfinite(left) ? left : 0.0;
  s.nearest_right_m = std::isfinite(right) ? right : 0.0;
  return s;
}

}  // namespace cornfusion::demo
