// The optimal confidence point cloud (DESIGN §5 step 11, paper eqs. 17-20): each sensor's
// registered rotation is compared with the IMU's in that sensor's frame, the errors give the two
// sensors' weights, and the per-object measurements and clouds are fused with them.
//
// Rotation error (per sensor): the angle of R_imu^T R_reg, both in the sensor's frame
// (rotation_error_rad). The paper's eqs. 17-18 subtract Euler angles component-wise; that form is
// rotation_error_componentwise_rad() (its norm is what eq. 19 uses), kept for comparison.
// Weights, FusionWeightsParams::mode (e_L, e_D the LiDAR's and the depth camera's errors):
//   "inverse_error" (default): w_L = e_D / (e_L + e_D), w_D = 1 - w_L (the less the disagreement
//     with the IMU, the more weight).
//   "paper_literal": eq. 19 as printed, k = e_L / (e_L + e_D) for the LiDAR (weights the LiDAR MORE
//     when it disagrees more).
//   "noise_model": inverse variances from the sensors' range error models at the object's range z,
//     sigma_D = depth_k_per_m z^2 (D435), sigma_L = lidar_sigma_near_m for z <= lidar_near_limit_m
//     else lidar_sigma_far_m (TM16: +-5 cm in 0.2-0.5 m, +-2 cm beyond), each times the IMU
//     agreement a = 1 / (1 + (e / agreement_scale_rad)^2): w_L = a_L/s_L^2 / (a_L/s_L^2 + a_D/s_D^2).
//   "object_noise_model": inverse variances of each sensor's sigma of its MEAN over the object
//     (SensorEvidence::object_sigma_m, object_noise.hpp): the depth camera's from its noise model with
//     spatially correlated errors, the LiDAR's from its disagreement with the depth camera on the object
//     over its last frames; times the IMU agreement factors only with object_noise_agreement.
// Degenerate cases: both errors 0 (inverse_error, paper_literal): 0.5 / 0.5; one sensor unavailable
// (missing, or its registration failed): the other gets 1; both unavailable: 0 / 0 and every fused
// value NaN.
// Eq. 20 adds point sets of different sizes; we fuse per object: a scalar or point measurement as
// w_L m_L + w_D m_D (a sensor without a value for this object: the other's value), and the cloud as
// the union of both sets, each LiDAR point weighted w_L / n_L and each depth point w_D / n_D, so the
// weighted centroid of the fused cloud is w_L c_L + w_D c_D (eq. 20 applied to the centroids).
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::fusion {

struct FusionWeightsParams {
  std::string mode = "inverse_error";   ///< "inverse_error" | "paper_literal" | "noise_model" | "object_noise_model"
  double depth_k_per_m = 0.01;          ///< noise_model: depth sigma = k z^2 [1/m]
  double lidar_sigma_near_m = 0.05;     ///< noise_model: LiDAR sigma up to lidar_near_limit_m [m]
  double lidar_sigma_far_m = 0.02;      ///< noise_model: LiDAR sigma beyond it [m]
  double lidar_near_limit_m = 0.5;      ///< [m]
  double agreement_scale_rad = 0.01;    ///< noise_model: error at which a sensor's weight factor halves [rad]
  double depth_correlated_fraction = 0.5;  ///< object_noise_model: share of the depth variance correlated in patches
  double depth_correlation_rad = 0.06;  ///< object_noise_model: angular size of such a patch [rad]
  bool object_noise_agreement = false;  ///< object_noise_model: also scale by noise_model's IMU agreement factors

  template <typename B>
  static void describe(B& p) {
    using P = FusionWeightsParams;
    p.field("fusion_mode", &P::mode, "fusion weights: inverse to the IMU error, the paper's eq. 19, or noise model x IMU agreement")
        .choices({"inverse_error", "paper_literal", "noise_model", "object_noise_model"});
    p.field("depth_k_per_m", &P::depth_k_per_m, "noise_model: depth error sigma = k z^2 [1/m]").greater_than(0.0).max(1.0);
    p.field("lidar_sigma_near_m", &P::lidar_sigma_near_m, "noise_model: LiDAR sigma up to lidar_near_limit_m [m]")
        .greater_than(0.0).max(1.0);
    p.field("lidar_sigma_far_m", &P::lidar_sigma_far_m, "noise_model: LiDAR sigma beyond it [m]").greater_than(0.0).max(1.0);
    p.field("lidar_near_limit_m", &P::lidar_near_limit_m, "noise_model: LiDAR near / far boundary [m]").range(0.0, 100.0);
    p.field("agreement_scale_rad", &P::agreement_scale_rad, "noise_model: rotation error halving a sensor's weight [rad]")
        .greater_than(0.0).max(3.2);
    p.field("depth_correlated_fraction", &P::depth_correlated_fraction,
            "object_noise_model: share of the depth error variance correlated over patches").range(0.0, 1.0);
    p.field("depth_correlation_rad", &P::depth_correlation_rad,
            "object_noise_model: angular size of a patch of correlated depth error [rad]").greater_than(0.0).max(3.2);
    p.field("object_noise_agreement", &P::object_noise_agreement,
            "object_noise_model: also scale the inverse variances by the sensors' IMU agreement (as noise_model)");
  }
};

/// @throws std::invalid_argument naming the field when a declaration of describe() is violated.
void validate(const FusionWeightsParams& params);

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// What one sensor contributes to the weights of one frame (or object).
struct SensorEvidence {
  bool available = false;              ///< false: no points, or its registration failed
  double rotation_error_rad = kNaN;    ///< >= 0 when available
  double range_m = kNaN;               ///< noise_model: the object's range from this sensor, > 0
  double object_sigma_m = kNaN;        ///< object_noise_model: sigma of the sensor's mean over the object, > 0
};

enum class FusionCase { kBoth, kBothZeroError, kLidarOnly, kDepthOnly, kNone };
/// "both", "both_zero_error", "lidar_only", "depth_only", "none".
const char* to_string(FusionCase c) noexcept;

struct FusionWeights {
  double lidar = 0.0;
  double depth = 0.0;  ///< lidar + depth == 1 except for kNone (0, 0)
  FusionCase fusion_case = FusionCase::kNone;
};

/// Angle [rad, 0..pi] of R_imu^T R_registration; both relative rotations in the same sensor frame.
double rotation_error_rad(const Eigen::Matrix3d& R_registration, const Eigen::Matrix3d& R_imu_in_sensor);

/// Eqs. 17-18 literally: the registration's Euler angles (pose6.hpp convention) minus the
/// component-wise integrated gyro (already in the sensor frame).
Eigen::Vector3d rotation_error_componentwise_rad(const Eigen::Matrix3d& R_registration,
                                                 const Eigen::Vector3d& phi_imu_componentwise_rad);

/// The per-point LiDAR sigma at range_m (lidar_sigma_near_m / lidar_sigma_far_m by lidar_near_limit_m).
double lidar_point_sigma_m(double range_m, const FusionWeightsParams& params);

/// The weights for one frame / object (see the file comment).
/// @throws std::invalid_argument as validate(), or for an available sensor with a negative or
///         non-finite error, or (noise_model) a range that is not finite and > 0, or
///         (object_noise_model) an object sigma that is not finite and > 0.
FusionWeights compute_fusion_weights(const SensorEvidence& lidar, const SensorEvidence& depth,
                                     const FusionWeightsParams& params);

/// w_L l + w_D d. A NaN value (the sensor measured nothing for this object): the other value alone;
/// both NaN or kNone: NaN.
double fuse_value(double lidar_value, double depth_value, const FusionWeights& weights);
/// Component-wise as fuse_value for a point (a point is NaN if any coordinate is).
Eigen::Vector3d fuse_point(const Eigen::Vector3d& lidar_point, const Eigen::Vector3d& depth_point,
                           const FusionWeights& weights);

struct WeightedCloud {
  std::vector<Eigen::Vector3d> points;  ///< the LiDAR points, then the depth points
  std::vector<double> weights;          ///< per point, summing to 1 (empty cloud: none)
  std::size_t num_lidar = 0;            ///< the first num_lidar points are the LiDAR's
};

/// The union with per-point weights (see the file comment). A sensor with an empty set or weight 0
/// contributes its points with weight 0; if the other set is empty, or for kNone, the remaining
/// points share the weight equally. Both empty: an empty cloud. Non-finite points are dropped.
WeightedCloud fuse_clouds(const std::vector<Eigen::Vector3d>& lidar_points,
                          const std::vector<Eigen::Vector3d>& depth_points, const FusionWeights& weights);

/// sum w_i p_i of a WeightedCloud; NaN for an empty one.
Eigen::Vector3d weighted_centroid(const WeightedCloud& cloud);

}  // namespace cornfusion::fusion
