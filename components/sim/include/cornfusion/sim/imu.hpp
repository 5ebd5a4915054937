// A MEMS IMU at 200 Hz: gyro and accelerometer with white noise, a random initial bias and a bias
// random walk (the continuous-time model of Kalibr / the IMU noise model of most VIO packages):
//   measured = true + bias + n,  n ~ N(0, noise_density^2 * rate_hz)      (per sample, per axis)
//   bias_{k+1} = bias_k + bias_random_walk * sqrt(1 / rate_hz) * N(0, 1)
//   bias_0 ~ N(0, initial_bias_sigma^2)
// So integrating the gyro over T seconds gives an angle error per axis with standard deviation
// sqrt(N_g^2 T + (sigma_b0 T)^2 + sigma_bw^2 T^3 / 3) (white noise, initial bias, bias walk).
// Defaults are of a BMI088-class MEMS unit (datasheet noise densities; bias figures typical of its
// class), not of a tactical-grade IMU.
//
// The accelerometer measures specific force in imu_link, f = R_world_imu^T (a_imu - g_world), with
// a_imu the acceleration of the IMU's own origin (lever arm through the angular rate and its
// derivative); at rest and level it reads +9.80665 m/s^2 on z.
#pragma once

#include <cstdint>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cornfusion/sim/trajectory.hpp"

namespace cornfusion::sim {

struct ImuParams {
  double rate_hz = 200.0;
  double gyro_noise_density_radps_rthz = 2.4e-4;   ///< BMI088: 0.014 deg/s/sqrt(Hz)
  double gyro_bias_random_walk_radps2_rthz = 2.0e-5;
  double gyro_initial_bias_sigma_radps = 1.7e-3;  ///< 0.1 deg/s after calibration at start-up
  double accel_noise_density_mps2_rthz = 1.9e-3;  ///< BMI088: ~190 ug/sqrt(Hz)
  double accel_bias_random_walk_mps3_rthz = 3.0e-4;
  double accel_initial_bias_sigma_mps2 = 0.02;
  Eigen::Vector3d gravity_world_mps2{0.0, 0.0, -9.80665};
};

/// @throws std::invalid_argument naming the first bad field: rate_hz <= 0, any noise figure < 0 or
///         not finite, gravity not finite.
void validate(const ImuParams& params);

/// What an ideal IMU at `T_base_imu` on a body in `state` measures (no noise, no bias).
struct ImuTruth {
  Eigen::Vector3d angular_velocity_radps = Eigen::Vector3d::Zero();  ///< imu_link axes
  Eigen::Vector3d specific_force_mps2 = Eigen::Vector3d::Zero();     ///< imu_link axes
};
ImuTruth ideal_imu(const BaseState& state, const Eigen::Isometry3d& T_base_imu, const Eigen::Vector3d& gravity_world_mps2);

struct ImuSample {
  double t_s = 0.0;
  Eigen::Vector3d angular_velocity_radps = Eigen::Vector3d::Zero();   ///< measured, imu_link
  Eigen::Vector3d linear_acceleration_mps2 = Eigen::Vector3d::Zero(); ///< measured specific force, imu_link
  // Ground truth.
  ImuTruth truth;
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();   ///< bias inside this sample
  Eigen::Vector3d accel_bias_mps2 = Eigen::Vector3d::Zero();
};

/// The IMU. Stateful: each measure() uses the current biases, then advances them by one sample
/// period (1 / rate_hz), so call it once per sample, at t_k = t_0 + k / rate_hz.
class ImuModel {
 public:
  /// @throws std::invalid_argument as validate().
  ImuModel(const ImuParams& params, const Eigen::Isometry3d& T_base_imu, uint64_t seed);

  const ImuParams& params() const { return params_; }
  double period_s() const { return 1.0 / params_.rate_hz; }

  /// The sample of the IMU at the instant of `state`.
  ImuSample measure(const BaseState& state);
  /// Convenience: measure(trajectory.state(t_s)).
  ImuSample measure(const Trajectory& trajectory, double t_s) { return measure(trajectory.state(t_s)); }

 private:
  ImuParams params_;
  Eigen::Isometry3d T_base_imu_;
  std::mt19937_64 rng_;
  Eigen::Vector3d gyro_bias_;
  Eigen::Vector3d accel_bias_;
};

}  // namespace cornfusion::sim
