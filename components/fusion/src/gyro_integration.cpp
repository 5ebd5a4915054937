#include "cornfusion/fusion/gyro_integration.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cornfusion/common/param_validator.hpp"

namespace cornfusion::fusion {

void validate(const GyroIntegrationParams& params) { common::validate_params(params, "GyroIntegrationParams"); }

const char* to_string(GyroStatus status) noexcept {
  switch (status) {
    case GyroStatus::kOk: return "ok";
    case GyroStatus::kNoSamples: return "no_samples";
    case GyroStatus::kGap: return "gap";
  }
  return "unknown";
}

namespace {

/// exp of a rotation vector as a unit quaternion (series near 0).
Eigen::Quaterniond exp_quaternion(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-12) return Eigen::Quaterniond(1.0, 0.5 * v.x(), 0.5 * v.y(), 0.5 * v.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, v / angle));
}

Eigen::Vector3d log_quaternion(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // shortest rotation
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  return 2.0 * std::atan2(s, q.w()) * q.vec() / s;
}

}  // namespace

GyroIntegration integrate_gyro(const std::vector<GyroSample>& samples, double t_begin_s, double t_end_s,
                               const GyroIntegrationParams& params) {
  validate(params);
  if (!std::isfinite(t_begin_s) || !std::isfinite(t_end_s) || t_end_s < t_begin_s) {
    throw std::invalid_argument("integrate_gyro: need finite t_begin_s <= t_end_s");
  }
  const Eigen::Vector3d bias(params.gyro_bias_rad_s[0], params.gyro_bias_rad_s[1], params.gyro_bias_rad_s[2]);
  GyroIntegration out;
  std::vector<GyroSample> s;
  s.reserve(samples.size());
  for (const GyroSample& x : samples) {
    if (!std::isfinite(x.stamp_s) || !x.angular_velocity_rad_s.allFinite()) {
      ++out.num_non_finite;
      continue;
    }
    s.push_back({x.stamp_s, x.angular_velocity_rad_s - bias});
  }
  if (s.empty()) return out;
  std::stable_sort(s.begin(), s.end(), [](const GyroSample& a, const GyroSample& b) { return a.stamp_s < b.stamp_s; });

  // omega at t: linear between the bracketing samples, held beyond the ends.
  auto omega_at = [&](double t) -> Eigen::Vector3d {
    if (t <= s.front().stamp_s) return s.front().angular_velocity_rad_s;
    if (t >= s.back().stamp_s) return s.back().angular_velocity_rad_s;
    const auto hi = std::upper_bound(s.begin(), s.end(), t,
                                     [](double v, const GyroSample& x) { return v < x.stamp_s; });
    const auto lo = hi - 1;
    const double span = hi->stamp_s - lo->stamp_s;
    const double f = span > 0.0 ? (t - lo->stamp_s) / span : 1.0;
    return (1.0 - f) * lo->angular_velocity_rad_s + f * hi->angular_velocity_rad_s;
  };

  // Knots: the interval ends and every sample stamp strictly inside.
  std::vector<double> knots{t_begin_s};
  for (const GyroSample& x : s) {
    if (x.stamp_s > t_begin_s && x.stamp_s < t_end_s && x.stamp_s > knots.back()) knots.push_back(x.stamp_s);
  }
  knots.push_back(t_end_s);
  for (const GyroSample& x : s) {
    if (x.stamp_s >= t_begin_s && x.stamp_s <= t_end_s) ++out.num_samples_used;
  }
  out.num_samples_used += (s.front().stamp_s < t_begin_s ? 1 : 0) + (s.back().stamp_s > t_end_s ? 1 : 0);

  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d phi = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_a = omega_at(knots.front());
  for (std::size_t k = 1; k < knots.size(); ++k) {
    const double dt = knots[k] - knots[k - 1];
    const Eigen::Vector3d w_b = omega_at(knots[k]);
    const Eigen::Vector3d w_mid = 0.5 * (w_a + w_b);
    q = (q * exp_quaternion(w_mid * dt)).normalized();  // body-frame increment
    phi += w_mid * dt;                                   // eqs. 14-16, trapezoid rule
    w_a = w_b;
  }
  out.q_begin_end = q;
  out.rotation_vector_rad = log_quaternion(q);
  out.phi_componentwise_rad = phi;
  out.extrapolated_s = std::max(0.0, std::min(s.front().stamp_s, t_end_s) - t_begin_s) +
                       std::max(0.0, t_end_s - std::max(s.back().stamp_s, t_begin_s));
  const bool gap = s.front().stamp_s > t_begin_s + params.max_extrapolation_s ||
                   s.back().stamp_s < t_end_s - params.max_extrapolation_s;
  out.status = gap ? GyroStatus::kGap : GyroStatus::kOk;
  return out;
}

Eigen::Vector3d rotate_into_frame(const Eigen::Matrix3d& R_sensor_imu, const Eigen::Vector3d& rotation_vector_imu_rad) {
  return R_sensor_imu * rotation_vector_imu_rad;
}

Eigen::Quaterniond rotate_into_frame(const Eigen::Matrix3d& R_sensor_imu, const Eigen::Quaterniond& q_imu) {
  const Eigen::Quaterniond r(R_sensor_imu);
  return (r * q_imu * r.conjugate()).normalized();
}

}  // namespace cornfusion::fusion
