#include "cornfusion/fusion/confidence_fusion.hpp"

#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include "cornfusion/fusion/pose6.hpp"
#include "cornfusion/common/param_validator.hpp"

namespace cornfusion::fusion {

void validate(const FusionWeightsParams& params) { common::validate_params(params, "FusionWeightsParams"); }

const char* to_string(FusionCase c) noexcept {
  switch (c) {
    case FusionCase::kBoth: return "both";
    case FusionCase::kBothZeroError: return "both_zero_error";
    case FusionCase::kLidarOnly: return "lidar_only";
    case FusionCase::kDepthOnly: return "depth_only";
    case FusionCase::kNone: return "none";
  }
  return "unknown";
}

double rotation_error_rad(const Eigen::Matrix3d& R_registration, const Eigen::Matrix3d& R_imu_in_sensor) {
  const Eigen::Matrix3d D = R_imu_in_sensor.transpose() * R_registration;
  // The angle from the quaternion (accurate near 0, unlike acos of the trace).
  const Eigen::Quaterniond q(D);
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

Eigen::Vector3d rotation_error_componentwise_rad(const Eigen::Matrix3d& R_registration,
                                                 const Eigen::Vector3d& phi_imu_componentwise_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_registration;
  return to_pose6(T).tail<3>() - phi_imu_componentwise_rad;
}

namespace {

void check_error(const SensorEvidence& s, const char* which) {
  if (!(std::isfinite(s.rotation_error_rad) && s.rotation_error_rad >= 0.0)) {
    throw std::invalid_argument(std::string("fusion weights: the ") + which +
                                " rotation error must be finite and >= 0, got " + std::to_string(s.rotation_error_rad));
  }
}

void check_range(const SensorEvidence& s, const char* which) {
  if (!(std::isfinite(s.range_m) && s.range_m > 0.0)) {
    throw std::invalid_argument(std::string("fusion weights (noise_model): the ") + which +
                                " range must be finite and > 0, got " + std::to_string(s.range_m));
  }
}

void check_sigma(const SensorEvidence& s, const char* which) {
  if (!(std::isfinite(s.object_sigma_m) && s.object_sigma_m > 0.0)) {
    throw std::invalid_argument(std::string("fusion weights (object_noise_model): the ") + which +
                                " object sigma must be finite and > 0, got " + std::to_string(s.object_sigma_m));
  }
}

}  // namespace

double lidar_point_sigma_m(double range_m, const FusionWeightsParams& params) {
  return range_m <= params.lidar_near_limit_m ? params.lidar_sigma_near_m : params.lidar_sigma_far_m;
}

FusionWeights compute_fusion_weights(const SensorEvidence& lidar, const SensorEvidence& depth,
                                     const FusionWeightsParams& params) {
  validate(params);
  FusionWeights w;
  if (lidar.available) check_error(lidar, "LiDAR");
  if (depth.available) check_error(depth, "depth");
  if (!lidar.available && !depth.available) return w;  // kNone, 0 / 0
  if (!depth.available) return {1.0, 0.0, FusionCase::kLidarOnly};
  if (!lidar.available) return {0.0, 1.0, FusionCase::kDepthOnly};

  const double eL = lidar.rotation_error_rad;
  const double eD = depth.rotation_error_rad;
  if (params.mode == "noise_model" || params.mode == "object_noise_model") {
    double sD = 0.0, sL = 0.0;
    if (params.mode == "noise_model") {
      check_range(lidar, "LiDAR");
      check_range(depth, "depth");
      sD = params.depth_k_per_m * depth.range_m * depth.range_m;
      sL = lidar_point_sigma_m(lidar.range_m, params);
    } else {
      check_sigma(lidar, "LiDAR");
      check_sigma(depth, "depth");
      sD = depth.object_sigma_m;
      sL = lidar.object_sigma_m;
    }
    const bool use_agreement = params.mode == "noise_model" || params.object_noise_agreement;
    auto agreement = [&](double e) {
      const double r = e / params.agreement_scale_rad;
      return use_agreement ? 1.0 / (1.0 + r * r) : 1.0;
    };
    const double vL = agreement(eL) / (sL * sL);
    const double vD = agreement(eD) / (sD * sD);
    // Both agreements underflow only for absurd errors (> 1e150 scales): fall back to the noise model.
    const double sum = vL + vD;
    if (!(sum > 0.0) || !std::isfinite(sum)) {
      const double uL = 1.0 / (sL * sL), uD = 1.0 / (sD * sD);
      return {uL / (uL + uD), uD / (uL + uD), FusionCase::kBoth};
    }
    return {vL / sum, vD / sum, FusionCase::kBoth};
  }
  const double sum = eL + eD;
  if (sum == 0.0) return {0.5, 0.5, FusionCase::kBothZeroError};
  const double k = params.mode == "paper_literal" ? eL / sum : eD / sum;
  return {k, 1.0 - k, FusionCase::kBoth};
}

double fuse_value(double lidar_value, double depth_value, const FusionWeights& weights) {
  if (weights.fusion_case == FusionCase::kNone) return kNaN;
  const bool l = std::isfinite(lidar_value), d = std::isfinite(depth_value);
  if (l && d) return weights.lidar * lidar_value + weights.depth * depth_value;
  if (l) return lidar_value;
  if (d) return depth_value;
  return kNaN;
}

Eigen::Vector3d fuse_point(const Eigen::Vector3d& lidar_point, const Eigen::Vector3d& depth_point,
                           const FusionWeights& weights) {
  if (weights.fusion_case == FusionCase::kNone) return Eigen::Vector3d::Constant(kNaN);
  const bool l = lidar_point.allFinite(), d = depth_point.allFinite();
  if (l && d) return weights.lidar * lidar_point + weights.depth * depth_point;
  if (l) return lidar_point;
  if (d) return depth_point;
  return Eigen::Vector3d::Constant(kNaN);
}

WeightedCloud fuse_clouds(const std::vector<Eigen::Vector3d>& lidar_points,
                          const std::vector<Eigen::Vector3d>& depth_points, const FusionWeights& weights) {
  WeightedCloud out;
  for (const auto& p : lidar_points) {
    if (p.allFinite()) out.points.push_back(p);
  }
  out.num_lidar = out.points.size();
  for (const auto& p : depth_points) {
    if (p.allFinite()) out.points.push_back(p);
  }
  const std::size_t nL = out.num_lidar, nD = out.points.size() - nL;
  if (nL + nD == 0) return out;
  double wL = weights.lidar, wD = weights.depth;
  if (weights.fusion_case == FusionCase::kNone) {
    wL = static_cast<double>(nL) / static_cast<double>(nL + nD);
    wD = 1.0 - wL;
  } else if (nL == 0) {
    wL = 0.0;
    wD = 1.0;
  } else if (nD == 0) {
    wL = 1.0;
    wD = 0.0;
  }
  out.weights.reserve(nL + nD);
  for (std::size_t i = 0; i < nL; ++i) out.weights.push_back(wL / static_cast<double>(nL));
  for (std::size_t i = 0; i < nD; ++i) out.weights.push_back(wD / static_cast<double>(nD));
  return out;
}

Eigen::Vector3d weighted_centroid(const WeightedCloud& cloud) {
  if (cloud.points.empty()) return Eigen::Vector3d::Constant(kNaN);
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < cloud.points.size(); ++i) c += cloud.weights[i] * cloud.points[i];
  return c;
}

}  // namespace cornfusion::fusion
