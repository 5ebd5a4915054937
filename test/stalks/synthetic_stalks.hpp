// Synthetic stalk points for the stalks tests and the benchmark: the side of a tilted cylinder that
// a viewer sees, with bands hidden by leaves, and Gaussian range noise. Seeded; header-only.
#pragma once

#include <cmath>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace cornfusion::stalks::testing {

struct StalkSpec {
  Eigen::Vector2d base_m = Eigen::Vector2d::Zero();  ///< where the axis meets z = 0 (x, y)
  double tilt_rad = 0.0;                             ///< from vertical
  double tilt_azimuth_rad = 0.0;                     ///< direction of the lean, from +x towards +y
  double diameter_m = 0.025;
  double z_min_m = 0.0, z_max_m = 0.5;               ///< heights of the seen part
  std::vector<std::pair<double, double>> hidden_z_m; ///< height bands without points (leaves in front)
};

inline Eigen::Vector3d axis_direction(const StalkSpec& s) {
  return {std::sin(s.tilt_rad) * std::cos(s.tilt_azimuth_rad), std::sin(s.tilt_rad) * std::sin(s.tilt_azimuth_rad),
          std::cos(s.tilt_rad)};
}

/// The axis point at height z.
inline Eigen::Vector3d axis_at(const StalkSpec& s, double z) {
  const Eigen::Vector3d d = axis_direction(s);
  return Eigen::Vector3d(s.base_m.x(), s.base_m.y(), 0.0) + (z / d.z()) * d;
}

/// `n` points on the half of the stalk's surface facing `viewer`, outside the hidden bands, with
/// isotropic Gaussian noise of `noise_m`.
inline std::vector<Eigen::Vector3d> sample_stalk(const StalkSpec& s, const Eigen::Vector3d& viewer, std::size_t n,
                                                 double noise_m, std::mt19937& rng) {
  const Eigen::Vector3d d = axis_direction(s);
  const Eigen::Vector3d u = d.unitOrthogonal(), v = d.cross(u);
  std::uniform_real_distribution<double> height(s.z_min_m, s.z_max_m), angle(0.0, 2.0 * M_PI);
  std::normal_distribution<double> noise(0.0, noise_m);
  std::vector<Eigen::Vector3d> out;
  out.reserve(n);
  for (std::size_t attempt = 0; out.size() < n; ++attempt) {
    if (attempt > 100 * n + 1000) throw std::invalid_argument("sample_stalk: the viewer sees (almost) nothing of it");
    const double z = height(rng);
    bool hidden = false;
    for (const auto& [lo, hi] : s.hidden_z_m) hidden = hidden || (z >= lo && z <= hi);
    if (hidden) continue;
    const double a = angle(rng);
    const Eigen::Vector3d normal = std::cos(a) * u + std::sin(a) * v;
    const Eigen::Vector3d p = axis_at(s, z) + 0.5 * s.diameter_m * normal;
    if (normal.dot(viewer - p) <= 0.0) continue;
    out.push_back(p + (noise_m > 0.0 ? Eigen::Vector3d(noise(rng), noise(rng), noise(rng)) : Eigen::Vector3d::Zero()));
  }
  return out;
}

}  // namespace cornfusion::stalks::testing
