#include "cornfusion/sim/lidar.hpp"

#include <algorithm>
#include <cmath>

#include "sensor_detail.hpp"

namespace cornfusion::sim {

namespace {
constexpr const char* kLidar = "LidarParams";
constexpr uint8_t kClassLeaf = 1;
constexpr uint8_t kClassStalk = 2;
}  // namespace

void validate(const LidarParams& p) {
  if (p.rings < 1) detail::throw_bad_param(kLidar, "rings", "must be >= 1", p.rings);
  if (p.rings > 65535) detail::throw_bad_param(kLidar, "rings", "must be <= 65535", p.rings);
  if (!(std::isfinite(p.vertical_fov_deg) && p.vertical_fov_deg >= 0.0 && p.vertical_fov_deg < 180.0)) {
    detail::throw_bad_param(kLidar, "vertical_fov_deg", "must be in [0, 180)", p.vertical_fov_deg);
  }
  if (p.vertical_fov_deg == 0.0 && p.rings != 1) {
    detail::throw_bad_param(kLidar, "vertical_fov_deg", "must be > 0 with more than one ring", p.vertical_fov_deg);
  }
  detail::require_positive(kLidar, "rotation_rate_hz", p.rotation_rate_hz);
  detail::require_positive(kLidar, "horizontal_resolution_deg", p.horizontal_resolution_deg);
  const double cols = 360.0 / p.horizontal_resolution_deg;
  if (std::fabs(cols - std::round(cols)) > 1e-6 || cols > 1e7) {
    detail::throw_bad_param(kLidar, "horizontal_resolution_deg", "must divide 360 deg into a whole number of columns",
                            p.horizontal_resolution_deg);
  }
  detail::require_non_negative(kLidar, "min_range_m", p.min_range_m);
  detail::require_positive(kLidar, "max_range_m", p.max_range_m);
  if (!(p.max_range_m > p.min_range_m)) detail::throw_bad_param(kLidar, "max_range_m", "must be > min_range_m", p.max_range_m);
  detail::require_non_negative(kLidar, "near_limit_m", p.near_limit_m);
  detail::require_non_negative(kLidar, "near_accuracy_m", p.near_accuracy_m);
  detail::require_non_negative(kLidar, "far_accuracy_m", p.far_accuracy_m);
  detail::require_probability(kLidar, "reflectivity_soil", p.reflectivity_soil);
  detail::require_probability(kLidar, "reflectivity_leaf", p.reflectivity_leaf);
  detail::require_probability(kLidar, "reflectivity_stalk", p.reflectivity_stalk);
  detail::require_probability(kLidar, "ring_bias_fraction", p.ring_bias_fraction);
}

Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& T_a, const Eigen::Isometry3d& T_b, double s) {
  const Eigen::Quaterniond qa(T_a.linear());
  const Eigen::Quaterniond qb(T_b.linear());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = qa.slerp(s, qb).toRotationMatrix();
  T.translation() = (1.0 - s) * T_a.translation() + s * T_b.translation();
  return T;
}

SpinningLidar::SpinningLidar(const LidarParams& params) : params_(params) {
  validate(params_);
  columns_ = static_cast<int>(std::lround(360.0 / params_.horizontal_resolution_deg));
  beams_lidar_.resize(static_cast<std::size_t>(columns_) * static_cast<std::size_t>(params_.rings));
  for (int c = 0; c < columns_; ++c) {
    const double az = column_azimuth_rad(c);
    for (int r = 0; r < params_.rings; ++r) {
      const double el = ring_elevation_rad(r);
      beams_lidar_[static_cast<std::size_t>(c) * static_cast<std::size_t>(params_.rings) + static_cast<std::size_t>(r)] =
          Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    }
  }
  std::mt19937_64 bias_rng(params_.ring_bias_seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  for (int r = 0; r < params_.rings; ++r) ring_bias_.push_back(unit(bias_rng));
}

double SpinningLidar::ring_bias_m(int ring, double range_m) const {
  return std::sqrt(params_.ring_bias_fraction) * range_sigma_m(range_m) * ring_bias_[static_cast<std::size_t>(ring)];
}

double SpinningLidar::ring_elevation_rad(int ring) const {
  if (params_.rings == 1) return 0.0;
  const double fov = detail::deg_to_rad(params_.vertical_fov_deg);
  return -0.5 * fov + fov * ring / (params_.rings - 1);
}

double SpinningLidar::column_azimuth_rad(int column) const {
  const double az = detail::deg_to_rad(params_.horizontal_resolution_deg) * column;
  return params_.clockwise ? -az : az;
}

double SpinningLidar::range_sigma_m(double range_m) const {
  const double a = range_m < params_.near_limit_m ? params_.near_accuracy_m : params_.far_accuracy_m;
  return params_.noise_model == RangeNoiseModel::kGaussianTwoSigma ? 0.5 * a : a / std::sqrt(3.0);
}

LidarScan SpinningLidar::scan(const RayCaster& scene, const Eigen::Isometry3d& T_world_lidar_start,
                              const Eigen::Isometry3d& T_world_lidar_end, std::mt19937_64& rng) const {
  const auto rings = static_cast<std::size_t>(params_.rings);
  const std::size_t n = beams_lidar_.size();
  std::vector<Eigen::Isometry3d> T_world_col(static_cast<std::size_t>(columns_));
  std::vector<Eigen::Vector3f> origins(n);
  std::vector<Eigen::Vector3f> dirs(n);
  for (int c = 0; c < columns_; ++c) {
    const auto cc = static_cast<std::size_t>(c);
    T_world_col[cc] = interpolate_pose(T_world_lidar_start, T_world_lidar_end, static_cast<double>(c) / columns_);
    const Eigen::Vector3f o = T_world_col[cc].translation().cast<float>();
    const Eigen::Matrix3d R = T_world_col[cc].linear();
    for (std::size_t r = 0; r < rings; ++r) {
      origins[cc * rings + r] = o;
      dirs[cc * rings + r] = (R * beams_lidar_[cc * rings + r]).normalized().cast<float>();
    }
  }
  // Cast ring by ring (consecutive columns of one ring are nearly parallel: coherent packets), in
  // batches that stay in cache; the hits go back to firing order.
  std::vector<RayHit> hits(n);
  {
    constexpr std::size_t kBatch = 1024;
    std::vector<Eigen::Vector3f> bo(kBatch), bd(kBatch);
    std::vector<RayHit> bh(kBatch);
    const auto cols = static_cast<std::size_t>(columns_);
    for (std::size_t r = 0; r < rings; ++r) {
      for (std::size_t c0 = 0; c0 < cols; c0 += kBatch) {
        const std::size_t m = std::min(kBatch, cols - c0);
        for (std::size_t k = 0; k < m; ++k) {
          bo[k] = origins[(c0 + k) * rings + r];
          bd[k] = dirs[(c0 + k) * rings + r];
        }
        scene.cast(bo.data(), bd.data(), m, static_cast<float>(params_.max_range_m), bh.data());
        for (std::size_t k = 0; k < m; ++k) hits[(c0 + k) * rings + r] = bh[k];
      }
    }
  }

  const bool at_end = params_.stamp == ScanStamp::kEnd;
  const Eigen::Isometry3d T_stamp_world = (at_end ? T_world_lidar_end : T_world_lidar_start).inverse();
  const double time_offset = at_end ? -period_s() : 0.0;
  const bool gaussian = params_.noise_model == RangeNoiseModel::kGaussianTwoSigma;
  detail::NormalSampler<std::mt19937_64> normal(rng);

  std::size_t returns = 0;
  for (std::size_t i = 0; i < n; ++i) returns += hits[i].hit ? 1 : 0;
  LidarScan s;
  for (auto* v : {&s.x_m, &s.y_m, &s.z_m, &s.intensity, &s.time_s, &s.range_true_m}) v->reserve(returns);
  s.ring.reserve(returns);
  s.instance_id.reserve(returns);
  for (std::size_t i = 0; i < n; ++i) {
    const RayHit& h = hits[i];
    if (!h.hit) continue;
    const double r_true = h.distance_m;
    if (r_true < params_.min_range_m || r_true > params_.max_range_m) continue;
    const std::size_t c = i / rings;
    const double a = r_true < params_.near_limit_m ? params_.near_accuracy_m : params_.far_accuracy_m;
    // The per-point part keeps 1 - ring_bias_fraction of the variance; the laser's bias the rest (a = 2 sigma).
    const double point_gain = std::sqrt(1.0 - params_.ring_bias_fraction);
    const double noise = point_gain * (gaussian ? 0.5 * a * normal() : a * (2.0 * detail::uniform01(rng) - 1.0)) +
                         ring_bias_m(static_cast<int>(i % rings), r_true);
    const double r_meas = r_true + noise;
    Eigen::Vector3d p = beams_lidar_[i] * r_meas;  // lidar_link at the firing instant
    if (params_.deskew) p = T_stamp_world * (T_world_col[c] * p);
    const double refl = h.object_class == kClassLeaf    ? params_.reflectivity_leaf
                        : h.object_class == kClassStalk ? params_.reflectivity_stalk
                                                        : params_.reflectivity_soil;
    const double cos_inc = std::fabs(static_cast<double>(h.normal_world.dot(dirs[i])));
    s.x_m.push_back(static_cast<float>(p.x()));
    s.y_m.push_back(static_cast<float>(p.y()));
    s.z_m.push_back(static_cast<float>(p.z()));
    s.intensity.push_back(static_cast<float>(std::clamp(255.0 * refl * cos_inc, 0.0, 255.0)));
    s.ring.push_back(static_cast<uint16_t>(i % rings));
    s.time_s.push_back(static_cast<float>(column_time_s(static_cast<int>(c)) + time_offset));
    s.instance_id.push_back(h.instance_id);
    s.range_true_m.push_back(h.distance_m);
  }
  return s;
}

}  // namespace cornfusion::sim
