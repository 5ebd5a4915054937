#include "cornfusion/sim/imu.hpp"

#include <cmath>

#include "sensor_detail.hpp"

namespace cornfusion::sim {

namespace {
constexpr const char* kImu = "ImuParams";

Eigen::Vector3d normal3(detail::NormalSampler<std::mt19937_64>& n) {
  const double x = n();
  const double y = n();
  const double z = n();
  return {x, y, z};
}
}  // namespace

void validate(const ImuParams& p) {
  detail::require_positive(kImu, "rate_hz", p.rate_hz);
  detail::require_non_negative(kImu, "gyro_noise_density_radps_rthz", p.gyro_noise_density_radps_rthz);
  detail::require_non_negative(kImu, "gyro_bias_random_walk_radps2_rthz", p.gyro_bias_random_walk_radps2_rthz);
  detail::require_non_negative(kImu, "gyro_initial_bias_sigma_radps", p.gyro_initial_bias_sigma_radps);
  detail::require_non_negative(kImu, "accel_noise_density_mps2_rthz", p.accel_noise_density_mps2_rthz);
  detail::require_non_negative(kImu, "accel_bias_random_walk_mps3_rthz", p.accel_bias_random_walk_mps3_rthz);
  detail::require_non_negative(kImu, "accel_initial_bias_sigma_mps2", p.accel_initial_bias_sigma_mps2);
  for (int i = 0; i < 3; ++i) detail::require_finite(kImu, "gravity_world_mps2", p.gravity_world_mps2[i]);
}

ImuTruth ideal_imu(const BaseState& st, const Eigen::Isometry3d& T_base_imu, const Eigen::Vector3d& g_world) {
  const Eigen::Matrix3d& R_world_base = st.T_world_base.linear();
  const Eigen::Matrix3d R_base_imu = T_base_imu.linear();
  const Eigen::Vector3d r_base = T_base_imu.translation();  // lever arm, base axes
  const Eigen::Vector3d& w = st.omega_base_radps;
  const Eigen::Vector3d& dw = st.alpha_base_radps2;
  // Acceleration of the IMU origin: a_base + R (dw x r + w x (w x r)).
  const Eigen::Vector3d a_imu_world = st.a_world_mps2 + R_world_base * (dw.cross(r_base) + w.cross(w.cross(r_base)));
  ImuTruth t;
  t.angular_velocity_radps = R_base_imu.transpose() * w;
  t.specific_force_mps2 = R_base_imu.transpose() * (R_world_base.transpose() * (a_imu_world - g_world));
  return t;
}

ImuModel::ImuModel(const ImuParams& params, const Eigen::Isometry3d& T_base_imu, uint64_t seed)
    : params_(params), T_base_imu_(T_base_imu), rng_(seed) {
  validate(params_);
  detail::NormalSampler<std::mt19937_64> n(rng_);
  gyro_bias_ = params_.gyro_initial_bias_sigma_radps * normal3(n);
  accel_bias_ = params_.accel_initial_bias_sigma_mps2 * normal3(n);
}

ImuSample ImuModel::measure(const BaseState& state) {
  const double dt = period_s();
  const double sqrt_rate = std::sqrt(params_.rate_hz);
  const double sqrt_dt = std::sqrt(dt);
  detail::NormalSampler<std::mt19937_64> n(rng_);
  ImuSample s;
  s.t_s = state.t_s;
  s.truth = ideal_imu(state, T_base_imu_, params_.gravity_world_mps2);
  s.gyro_bias_radps = gyro_bias_;
  s.accel_bias_mps2 = accel_bias_;
  s.angular_velocity_radps =
      s.truth.angular_velocity_radps + gyro_bias_ + params_.gyro_noise_density_radps_rthz * sqrt_rate * normal3(n);
  s.linear_acceleration_mps2 =
      s.truth.specific_force_mps2 + accel_bias_ + params_.accel_noise_density_mps2_rthz * sqrt_rate * normal3(n);
  gyro_bias_ += params_.gyro_bias_random_walk_radps2_rthz * sqrt_dt * normal3(n);
  accel_bias_ += params_.accel_bias_random_walk_mps3_rthz * sqrt_dt * normal3(n);
  return s;
}

}  // namespace cornfusion::sim
