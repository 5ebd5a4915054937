// A 16-line spinning LiDAR like the TM16 of the paper's prototype: 16 rings spread evenly over
// +-15 deg, 360 deg at 10 Hz, 0.2-150 m, ranging accuracy +-5 cm in 0.2-0.5 m and +-2 cm beyond.
//
// Sweep and timing: the head turns once per 1 / rotation_rate_hz; column c (c = 0 .. columns-1) fires
// at t_c = c / columns / rotation_rate_hz after the sweep start, all 16 lasers of a column at once, at
// azimuth c * horizontal_resolution (counter-clockwise from +x seen from above, or clockwise). The
// sensor pose of column c is interpolated (slerp / lerp) between the sweep's start and end poses.
//
// Output frame (what a raw driver publishes): each point in lidar_link *as it was when the point was
// measured*, stamped with the sweep start (ScanStamp::kStart, time in [0, period)) or end (kEnd, time
// in (-period, 0]); a consumer de-skews with the per-point time. `deskew = true` instead expresses every
// point in lidar_link at the stamp (ideal motion compensation, for ground truth and experiments).
//
// Range noise: along the beam, `near_accuracy_m` for true ranges below `near_limit_m`, else
// `far_accuracy_m`. The spec's "+-a" is read as a = 2 sigma of a Gaussian (95.4 % inside, the usual
// datasheet meaning; default) or as the bound of a uniform error (RangeNoiseModel::kUniform).
// A point exists when the beam hits a surface at a true range in [min_range_m, max_range_m].
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cornfusion/sim/ray_caster.hpp"

namespace cornfusion::sim {

enum class RangeNoiseModel {
  kGaussianTwoSigma,  ///< accuracy = 2 sigma
  kUniform,           ///< accuracy = half-width of a uniform error
};

enum class ScanStamp {
  kStart,  ///< stamp = sweep start, time >= 0
  kEnd,    ///< stamp = sweep end, time <= 0
};

struct LidarParams {
  int rings = 16;
  double vertical_fov_deg = 30.0;           ///< rings evenly from -fov/2 (ring 0) to +fov/2
  double rotation_rate_hz = 10.0;
  double horizontal_resolution_deg = 0.2;   ///< must divide 360 into a whole number of columns
  bool clockwise = false;                   ///< spin direction seen from above (+z)
  double min_range_m = 0.2;
  double max_range_m = 150.0;
  double near_limit_m = 0.5;
  double near_accuracy_m = 0.05;
  double far_accuracy_m = 0.02;
  RangeNoiseModel noise_model = RangeNoiseModel::kGaussianTwoSigma;
  /// Share of the range error variance that is a per-laser bias (intrinsic calibration residuals of a
  /// multi-beam unit: each laser reads a little long or short, the same every sweep): laser r adds
  /// sqrt(f) * sigma(range) * b_r, b_r ~ N(0, 1) drawn once from ring_bias_seed; the rest stays per point.
  double ring_bias_fraction = 0.5;
  uint64_t ring_bias_seed = 1;
  ScanStamp stamp = ScanStamp::kStart;
  bool deskew = false;
  // Intensity = 255 * reflectivity(class) * cos(incidence), clamped to [0, 255].
  double reflectivity_soil = 0.25;   ///< 905 nm: dry soil ~0.2-0.3
  double reflectivity_leaf = 0.50;   ///< green vegetation is bright in the near infrared
  double reflectivity_stalk = 0.40;
};

/// @throws std::invalid_argument naming the first bad field: rings < 1, fov not in [0, 180) (fov 0
///         needs rings == 1), rates / resolution <= 0, 360 / resolution not an integer (within 1e-6),
///         min_range < 0, max_range <= min_range, negative accuracies, reflectivities outside [0, 1].
void validate(const LidarParams& params);

/// Structure-of-arrays cloud, one entry per return, in firing order (column by column, rings
/// 0 .. rings-1 within a column). Ring 0 is the lowest beam.
struct LidarScan {
  std::vector<float> x_m, y_m, z_m;     ///< lidar_link (see the file comment for which instant)
  std::vector<float> intensity;         ///< 0 .. 255
  std::vector<uint16_t> ring;
  std::vector<float> time_s;            ///< relative to the stamp
  std::vector<uint32_t> instance_id;    ///< ground truth: what the beam hit
  std::vector<float> range_true_m;      ///< ground truth: noise-free range along the beam
  std::size_t size() const { return x_m.size(); }
};

/// The LiDAR. Construction validates and precomputes the beam directions; scan() is const and
/// thread-safe given distinct rngs.
class SpinningLidar {
 public:
  /// @throws std::invalid_argument as validate().
  explicit SpinningLidar(const LidarParams& params);

  const LidarParams& params() const { return params_; }
  int columns() const { return columns_; }
  double period_s() const { return 1.0 / params_.rotation_rate_hz; }
  /// Elevation of `ring` in radians. @pre 0 <= ring < rings.
  double ring_elevation_rad(int ring) const;
  /// Azimuth of `column` in radians in lidar_link (counter-clockwise from +x). @pre 0 <= column < columns().
  double column_azimuth_rad(int column) const;
  /// Firing time of `column` after the sweep start.
  double column_time_s(int column) const { return column * period_s() / columns_; }
  /// 1-sigma range noise at true range `range_m` (for the uniform model: half-width / sqrt(3)); bias and
  /// per-point parts together.
  double range_sigma_m(double range_m) const;
  /// Laser `ring`'s bias at true range `range_m` [m] (its share ring_bias_fraction of the variance).
  double ring_bias_m(int ring, double range_m) const;

  /// One sweep. T_world_lidar_start/end: lidar_link in the world at the sweep start and at its end
  /// (start + period). Same rng state -> bit-identical scan.
  LidarScan scan(const RayCaster& scene, const Eigen::Isometry3d& T_world_lidar_start,
                 const Eigen::Isometry3d& T_world_lidar_end, std::mt19937_64& rng) const;

 private:
  LidarParams params_;
  int columns_ = 0;
  std::vector<Eigen::Vector3d> beams_lidar_;  ///< unit, [column * rings + ring]
  std::vector<double> ring_bias_;             ///< b_r per ring (unit normal draws)
};

/// Pose at fraction `s` in [0, 1] between two poses (slerp of the rotation, lerp of the translation).
Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& T_a, const Eigen::Isometry3d& T_b, double s);

}  // namespace cornfusion::sim
