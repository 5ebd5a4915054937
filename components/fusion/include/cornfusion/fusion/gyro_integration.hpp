// The IMU's rotation between two frames (DESIGN §5 step 10, paper eqs. 14-16): the gyro integrated
// over [t_begin, t_end], bias removed, then expressed in each sensor's frame.
//
// The paper integrates each axis separately (phi'_i = integral of omega_i dt, eqs. 14-16), which is
// the rotation only if the axis of rotation is fixed. We integrate the orientation: omega(t) is the
// piecewise-linear interpolation of the bias-corrected samples (by their timestamps), and over each
// piece [t_a, t_b] the quaternion is advanced by exp(omega_mid (t_b - t_a)), omega_mid the mean of
// the two ends (midpoint rule on the linear piece: exact for a fixed axis, second order otherwise).
// The component-wise integral of eqs. 14-16 (trapezoid rule on the same pieces) is returned too.
// Outside the samples' span omega is held at the nearest sample (and flagged).
//
// Frames: samples are in the IMU frame; R_begin_end = R_imu(t_begin)^T R_imu(t_end), the rotation of
// the IMU frame at t_end relative to t_begin — the same sense as a registration's T_prev_curr. In a
// sensor frame S (R_S_imu from the extrinsics): R_S = R_S_imu R_begin_end R_S_imu^T, whose rotation
// vector is R_S_imu times the IMU's (rotate_into_frame()).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace cornfusion::fusion {

struct GyroSample {
  double stamp_s = 0.0;                                   ///< sample time [s]
  Eigen::Vector3d angular_velocity_rad_s = Eigen::Vector3d::Zero();  ///< IMU frame
};

struct GyroIntegrationParams {
  std::vector<double> gyro_bias_rad_s = {0.0, 0.0, 0.0};  ///< bias estimate subtracted from every sample, IMU frame
  double max_extrapolation_s = 0.05;  ///< the samples must reach within this of both ends [s]

  template <typename B>
  static void describe(B& p) {
    using P = GyroIntegrationParams;
    p.field("gyro_bias_rad_s", &P::gyro_bias_rad_s, "gyro bias estimate, IMU frame x, y, z [rad/s]").range(-10.0, 10.0);
    p.field("max_extrapolation_s", &P::max_extrapolation_s, "the samples must reach within this of both ends [s]")
        .range(0.0, 10.0);
    p.check("gyro_bias_rad_s", [](const P& v) -> std::string {
      return v.gyro_bias_rad_s.size() == 3 ? "" : "needs 3 values (x, y, z)";
    });
  }
};

/// @throws std::invalid_argument naming the field when a declaration of describe() is violated.
void validate(const GyroIntegrationParams& params);

enum class GyroStatus {
  kOk,
  kNoSamples,       ///< no finite sample: the rotation is the identity
  kGap,             ///< the samples end more than max_extrapolation_s before an end of the interval
};
/// "ok", "no_samples", "gap".
const char* to_string(GyroStatus status) noexcept;

struct GyroIntegration {
  GyroStatus status = GyroStatus::kNoSamples;
  Eigen::Quaterniond q_begin_end = Eigen::Quaterniond::Identity();  ///< R_imu(begin)^T R_imu(end)
  Eigen::Vector3d rotation_vector_rad = Eigen::Vector3d::Zero();    ///< axis * angle of q_begin_end
  Eigen::Vector3d phi_componentwise_rad = Eigen::Vector3d::Zero();  ///< eqs. 14-16 literally
  std::size_t num_samples_used = 0;     ///< samples inside [t_begin, t_end] plus the bracketing ones
  std::size_t num_non_finite = 0;       ///< samples skipped (non-finite stamp or rate)
  double extrapolated_s = 0.0;          ///< interval time not covered by samples (held values)
};

/// Integrates `samples` (any order; sorted by stamp internally, equal stamps keep their order) over
/// [t_begin_s, t_end_s]. t_end_s == t_begin_s: the identity with status kOk if a sample is near.
/// @throws std::invalid_argument if t_begin_s or t_end_s is not finite or t_end_s < t_begin_s, or as
///         validate().
GyroIntegration integrate_gyro(const std::vector<GyroSample>& samples, double t_begin_s, double t_end_s,
                               const GyroIntegrationParams& params);

/// A rotation vector of the IMU frame expressed in frame S: R_S_imu * v.
Eigen::Vector3d rotate_into_frame(const Eigen::Matrix3d& R_sensor_imu, const Eigen::Vector3d& rotation_vector_imu_rad);

/// A relative rotation of the IMU frame expressed in frame S: R_S_imu R R_S_imu^T.
Eigen::Quaterniond rotate_into_frame(const Eigen::Matrix3d& R_sensor_imu, const Eigen::Quaterniond& q_imu);

}  // namespace cornfusion::fusion
