// Gyro integration (gyro_integration.hpp): known constant and varying rotations, bias removal,
// intervals between samples, the component-wise form of eqs. 14-16, the frame change, edge cases.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "cornfusion/fusion/gyro_integration.hpp"

namespace cf = cornfusion::fusion;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

double angle_between(const Quaterniond& a, const Quaterniond& b) { return a.angularDistance(b); }

std::vector<cf::GyroSample> sample(double t0, double t1, double rate_hz, const std::function<Vector3d(double)>& omega) {
  std::vector<cf::GyroSample> s;
  const auto n = static_cast<int>(std::llround((t1 - t0) * rate_hz));
  for (int k = 0; k <= n; ++k) {
    const double t = t0 + k / rate_hz;
    s.push_back({t, omega(t)});
  }
  return s;
}

Matrix3d rz(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }
Matrix3d rx(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix(); }

// A rotation whose axis moves: R(t) = Rz(alpha(t)) Rx(beta(t)), alpha = 0.8 t, beta = 0.3 sin(5 t).
// Body rate: omega = R^T dR/dt = (beta', alpha' sin beta, alpha' cos beta).
Matrix3d coning_R(double t) { return rz(0.8 * t) * rx(0.3 * std::sin(5.0 * t)); }
Vector3d coning_omega(double t) {
  const double b = 0.3 * std::sin(5.0 * t), db = 1.5 * std::cos(5.0 * t), da = 0.8;
  return {db, da * std::sin(b), da * std::cos(b)};
}

}  // namespace

TEST(FusionGyroIntegration, ConstantRateAboutAFixedAxisIsExact) {
  const Vector3d w(0.1, -0.2, 0.35);
  const auto s = sample(10.0, 10.2, 200.0, [&](double) { return w; });
  const auto r = cf::integrate_gyro(s, 10.013, 10.187, {});  // ends between samples
  EXPECT_EQ(r.status, cf::GyroStatus::kOk);
  const Vector3d expected = w * (10.187 - 10.013);
  EXPECT_LT((r.rotation_vector_rad - expected).norm(), 1e-12);
  EXPECT_LT((r.phi_componentwise_rad - expected).norm(), 1e-12);  // eqs. 14-16 agree for a fixed axis
}

TEST(FusionGyroIntegration, LinearlyVaryingRateAboutAFixedAxisIsExact) {
  const Vector3d axis = Vector3d(1.0, 2.0, -0.5).normalized();
  // |omega| = 0.2 + 3 t: the angle is 0.2 T + 1.5 T^2; the midpoint rule on linear pieces is exact.
  const auto s = sample(0.0, 0.1, 200.0, [&](double t) { return Vector3d((0.2 + 3.0 * t) * axis); });
  const auto r = cf::integrate_gyro(s, 0.0, 0.1, {});
  EXPECT_LT((r.rotation_vector_rad - (0.2 * 0.1 + 1.5 * 0.01) * axis).norm(), 1e-12);
}

// The midpoint rule on a moving axis is second order: at 200 Hz over 0.1 s the error is ~1e-6 rad
// (|d omega/dt| |omega| dt^2 T / 12 with |omega| ~ 1.7 rad/s, |d omega/dt| ~ 7.5 rad/s^2), and
// halving dt divides it by ~4.
TEST(FusionGyroIntegration, VaryingAxisConvergesToTheTrueRotationAtSecondOrder) {
  const double t0 = 0.3, t1 = 0.4;
  const Quaterniond truth(coning_R(t0).transpose() * coning_R(t1));
  double previous = 0.0;
  for (double rate : {200.0, 400.0, 800.0}) {
    const auto r = cf::integrate_gyro(sample(t0, t1, rate, coning_omega), t0, t1, {});
    const double err = angle_between(r.q_begin_end, truth);
    if (rate == 200.0) {
      EXPECT_LT(err, 1e-5);
    }
    if (previous > 0.0) {
      EXPECT_GT(previous / err, 3.0) << "rate " << rate;
    }
    previous = err;
  }
  // Eqs. 14-16 (per-axis integrals) miss the coupling of the moving axis.
  const auto r = cf::integrate_gyro(sample(t0, t1, 200.0, coning_omega), t0, t1, {});
  const Vector3d truth_vec = Eigen::AngleAxisd(truth).angle() * Eigen::AngleAxisd(truth).axis();
  EXPECT_GT((r.phi_componentwise_rad - truth_vec).norm(), 10.0 * (r.rotation_vector_rad - truth_vec).norm());
}

TEST(FusionGyroIntegration, BiasEstimateIsSubtracted) {
  const Vector3d w(0.05, 0.0, -0.1), bias(0.01, -0.02, 0.003);
  const auto s = sample(0.0, 0.1, 200.0, [&](double) { return Vector3d(w + bias); });
  cf::GyroIntegrationParams p;
  p.gyro_bias_rad_s = {bias.x(), bias.y(), bias.z()};
  EXPECT_LT((cf::integrate_gyro(s, 0.0, 0.1, p).rotation_vector_rad - 0.1 * w).norm(), 1e-12);
  EXPECT_GT((cf::integrate_gyro(s, 0.0, 0.1, {}).rotation_vector_rad - 0.1 * w).norm(), 0.05 * bias.norm());
}

TEST(FusionGyroIntegration, SampleOrderDoesNotMatter) {
  auto s = sample(0.3, 0.4, 200.0, coning_omega);
  const auto sorted = cf::integrate_gyro(s, 0.31, 0.39, {});
  std::mt19937 rng(3);
  std::shuffle(s.begin(), s.end(), rng);
  const auto shuffled = cf::integrate_gyro(s, 0.31, 0.39, {});
  EXPECT_LT(angle_between(sorted.q_begin_end, shuffled.q_begin_end), 1e-15);
  EXPECT_EQ(sorted.num_samples_used, shuffled.num_samples_used);
}

TEST(FusionGyroIntegration, NoSamplesGivesTheIdentity) {
  const auto r = cf::integrate_gyro({}, 0.0, 0.1, {});
  EXPECT_EQ(r.status, cf::GyroStatus::kNoSamples);
  EXPECT_EQ(r.rotation_vector_rad, Vector3d::Zero());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto bad = cf::integrate_gyro({{nan, Vector3d::Zero()}, {0.05, Vector3d(nan, 0, 0)}}, 0.0, 0.1, {});
  EXPECT_EQ(bad.status, cf::GyroStatus::kNoSamples);
  EXPECT_EQ(bad.num_non_finite, 2u);
}

TEST(FusionGyroIntegration, SamplesEndingEarlyAreAGapAndHeld) {
  const Vector3d w(0.0, 0.0, 0.2);
  const auto s = sample(0.0, 0.05, 200.0, [&](double) { return w; });
  cf::GyroIntegrationParams p;
  p.max_extrapolation_s = 0.02;
  const auto r = cf::integrate_gyro(s, 0.0, 0.1, p);
  EXPECT_EQ(r.status, cf::GyroStatus::kGap);
  EXPECT_NEAR(r.extrapolated_s, 0.05, 1e-12);
  EXPECT_LT((r.rotation_vector_rad - 0.1 * w).norm(), 1e-12);  // the last rate held
  p.max_extrapolation_s = 0.06;
  EXPECT_EQ(cf::integrate_gyro(s, 0.0, 0.1, p).status, cf::GyroStatus::kOk);
}

TEST(FusionGyroIntegration, InvalidIntervalOrParametersThrow) {
  EXPECT_THROW(cf::integrate_gyro({}, 1.0, 0.5, {}), std::invalid_argument);
  EXPECT_THROW(cf::integrate_gyro({}, std::numeric_limits<double>::quiet_NaN(), 0.5, {}), std::invalid_argument);
  cf::GyroIntegrationParams p;
  p.gyro_bias_rad_s = {0.0, 0.0};
  EXPECT_THROW(cf::integrate_gyro({}, 0.0, 0.1, p), std::invalid_argument);
}

TEST(FusionGyroIntegration, EmptyIntervalIsTheIdentity) {
  const auto s = sample(0.0, 0.1, 200.0, [](double) { return Vector3d(1.0, 0.0, 0.0); });
  const auto r = cf::integrate_gyro(s, 0.05, 0.05, {});
  EXPECT_EQ(r.status, cf::GyroStatus::kOk);
  EXPECT_EQ(r.rotation_vector_rad.norm(), 0.0);
}

// A sensor S mounted with R_S_imu sees the same physical rotation: as a matrix R_S_imu R R_S_imu^T,
// as a rotation vector R_S_imu v; and the sensor's own gyro (rates R_S_imu omega) integrates to it.
TEST(FusionGyroIntegration, RotationIntoASensorFrame) {
  const Matrix3d R_S_imu = (Eigen::AngleAxisd(-M_PI / 2, Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(-M_PI / 2 - 0.17, Vector3d::UnitX())).toRotationMatrix();  // optical-like
  const auto s_imu = sample(0.3, 0.4, 200.0, coning_omega);
  std::vector<cf::GyroSample> s_sensor;
  for (const auto& x : s_imu) s_sensor.push_back({x.stamp_s, R_S_imu * x.angular_velocity_rad_s});
  const auto imu = cf::integrate_gyro(s_imu, 0.3, 0.4, {});
  const auto direct = cf::integrate_gyro(s_sensor, 0.3, 0.4, {});
  const Quaterniond in_sensor = cf::rotate_into_frame(R_S_imu, imu.q_begin_end);
  EXPECT_LT(angle_between(in_sensor, direct.q_begin_end), 1e-12);
  EXPECT_LT((cf::rotate_into_frame(R_S_imu, imu.rotation_vector_rad) - direct.rotation_vector_rad).norm(), 1e-12);
  EXPECT_LT((Matrix3d(in_sensor) - R_S_imu * Matrix3d(imu.q_begin_end) * R_S_imu.transpose()).norm(), 1e-12);
}
