// Gyro integration (gyro_integration.hpp): known constant and varying rotations, bias removal,
// intervals between samples, the component-wise form of eqs. 14-16, the frame change, edge cases; the gyro
// bias estimator on the simulator's IMU model (components/sim imu.hpp) and robot trajectories.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "cornfusion/fusion/gyro_integration.hpp"
#include "cornfusion/sim/imu.hpp"
#include "cornfusion/sim/trajectory.hpp"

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

// ---- gyro bias estimation (GyroBiasEstimator) on the simulator's IMU model ------------------------------------
namespace {

namespace sim = cornfusion::sim;

/// The simulator's IMU (BMI088-class defaults, the estimator's defaults too) on `trajectory` from t0 for
/// duration_s, as the estimator's readings; `truth` gets each sample's true bias and rate.
struct Recorded {
  std::vector<cf::ImuReading> readings;
  std::vector<sim::ImuSample> truth;
};
Recorded record(const sim::Trajectory& trajectory, double t0_s, double duration_s, uint64_t seed,
                const sim::ImuParams& ip = {}) {
  sim::ImuModel imu(ip, Eigen::Isometry3d::Identity(), seed);
  Recorded r;
  const auto n = static_cast<int>(std::llround(duration_s * ip.rate_hz));
  for (int k = 0; k < n; ++k) {
    const sim::ImuSample s = imu.measure(trajectory, t0_s + k / ip.rate_hz);
    r.truth.push_back(s);
    r.readings.push_back({s.t_s, s.angular_velocity_radps, true, s.linear_acceleration_mps2});
  }
  return r;
}

sim::TrajectoryParams standing() {
  sim::TrajectoryParams p;
  p.speed_mps = 0.0;
  return p;
}

/// The drive scenario's motion: 0.1 m/s along the row, the default terrain wobble, no stops.
sim::TrajectoryParams driving(uint64_t seed) {
  sim::TrajectoryParams p;
  p.speed_mps = 0.1;
  p.seed = seed;
  return p;
}

cf::GyroBiasParams estimator_params(const sim::ImuParams& ip = {}) {
  cf::GyroBiasParams p;
  p.gyro_noise_density_rad_s_rthz = ip.gyro_noise_density_radps_rthz;
  p.accel_noise_density_mps2_rthz = ip.accel_noise_density_mps2_rthz;
  p.gyro_bias_random_walk_rad_s2_rthz = ip.gyro_bias_random_walk_radps2_rthz;
  p.gyro_bias_prior_sigma_rad_s = ip.gyro_initial_bias_sigma_radps;
  return p;
}

}  // namespace

TEST(FusionGyroBias, BeforeAnyStationaryWindowTheFixedValueAndThePrior) {
  const cf::GyroBiasParams p;
  cf::GyroBiasEstimator e(p, Vector3d(1e-3, -2e-3, 0.5e-3));
  EXPECT_EQ(e.bias_rad_s(), Vector3d(1e-3, -2e-3, 0.5e-3));
  EXPECT_FALSE(e.state().estimated);
  EXPECT_NEAR(e.state().standard_error_rad_s.x(), p.gyro_bias_prior_sigma_rad_s, 1e-15);
}

// Standing (no bias walk, so the truth is one value): the estimate is the mean of the used samples, whose
// standard error is the white noise's N / sqrt(T_used) (with the prior: 1 / sqrt(1 / sigma0^2 + T_used / N^2)).
// Over 8 seeds x 3 axes every error is within 4 standard errors and their RMS, in standard errors, is
// within the chi-square (24 dof) 0.1 % .. 99.9 % range — the reported error is the real one, not merely a bound.
TEST(FusionGyroBias, StandingRobotBiasRecoveredWithinTheNoiseImpliedStandardError) {
  sim::ImuParams ip;
  ip.gyro_bias_random_walk_radps2_rthz = 0.0;
  const sim::Trajectory traj(standing());
  double sum_sq = 0.0;
  int count = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE(seed);
    const Recorded r = record(traj, 0.0, 20.0, seed, ip);
    cf::GyroBiasEstimator e(estimator_params(ip), Vector3d::Zero());
    e.add(r.readings);
    const cf::GyroBiasState& s = e.state();
    ASSERT_TRUE(s.estimated);
    // About 25 tests per window at 4 sigma: now and then one rejects a window and splits the period.
    EXPECT_LE(s.windows_moving, 2u);
    EXPECT_EQ(s.stationary_periods, 1u + s.windows_moving);
    EXPECT_GE(s.windows_used, 90u);  // 100 windows of 0.2 s, less the edges (and the open one)
    const double n = ip.gyro_noise_density_radps_rthz, s0 = ip.gyro_initial_bias_sigma_radps;
    const double t_used = static_cast<double>(s.samples_used) / ip.rate_hz;
    const double se = 1.0 / std::sqrt(1.0 / (s0 * s0) + t_used / (n * n));
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(s.standard_error_rad_s[i], se, 1e-3 * se);
      EXPECT_NEAR(s.standard_error_rad_s[i], n / std::sqrt(t_used), 0.02 * se);
      const double err = s.bias_rad_s[i] - r.truth.back().gyro_bias_radps[i];
      EXPECT_LT(std::abs(err), 4.0 * se) << "axis " << i;
      sum_sq += (err / se) * (err / se);
      ++count;
    }
  }
  EXPECT_GT(sum_sq / count, 8.1 / 24.0);
  EXPECT_LT(sum_sq / count, 51.2 / 24.0);
}

// The drive scenario never stops. With the stage's evidence of motion (mark_moving per 0.1 s frame, as its
// registrations give it) no window is used over a minute of driving (40 terrain seeds): the estimate stays the
// fixed value, nothing changes there.
TEST(FusionGyroBias, DrivingRobotWithMotionEvidenceIsNeverStationary) {
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    SCOPED_TRACE(seed);
    const Recorded r = record(sim::Trajectory(driving(seed)), 0.0, 60.0, 100 + seed);
    cf::GyroBiasEstimator e(estimator_params(), Vector3d(2e-4, 0.0, -1e-4));
    for (std::size_t k = 0; k < r.readings.size(); ++k) {
      if (k % 20 == 0) e.mark_moving(r.readings[k].stamp_s, r.readings[k].stamp_s + 0.1);
      e.add(r.readings[k]);
    }
    EXPECT_EQ(e.state().windows_stationary, 0u);
    EXPECT_EQ(e.state().windows_used, 0u);
    EXPECT_FALSE(e.state().estimated);
    EXPECT_EQ(e.bias_rad_s(), Vector3d(2e-4, 0.0, -1e-4));
  }
}

// The IMU alone: driving at 0.1 m/s over the terrain, the body turns at 1e-3..5e-3 rad/s, slowly varying — close
// to what a 1.5 s stand can tell from a bias (the gyro mean's 4 sigma over 1.5 s is 8e-4 rad/s; about the vertical
// the accelerometer sees nothing). Most of the 40 one-minute drives have no period (stationary windows, yes, but
// no 1.5 s of them), and where one has, the estimate is off by at most the gates' width.
TEST(FusionGyroBias, DrivingRobotImuOnlyRarelyLooksStationaryAndThenWithinTheGate) {
  int with_period = 0;
  const cf::GyroBiasParams p = estimator_params();
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    SCOPED_TRACE(seed);
    const Recorded r = record(sim::Trajectory(driving(seed)), 0.0, 60.0, 100 + seed);
    cf::GyroBiasEstimator e(p, Vector3d::Zero());
    e.add(r.readings);
    EXPECT_GE(e.state().windows_moving, 75u);  // of 300: a quarter at least fail a test of their own
    if (e.state().stationary_periods > 0) ++with_period;
    const double gate = p.zupt_gate_sigma * p.gyro_bias_prior_sigma_rad_s;
    EXPECT_LT((e.bias_rad_s() - r.truth.back().gyro_bias_radps).cwiseAbs().maxCoeff(), gate);
  }
  std::printf("IMU-only drives with a stationary period: %d of 40\n", with_period);
  EXPECT_LE(with_period, 6);
}

// mark_moving() vetoes the windows it overlaps, only those: a standing robot with 0.3 s marked at 5 s.
TEST(FusionGyroBias, MarkedIntervalsSplitAStand) {
  const Recorded r = record(sim::Trajectory(standing()), 0.0, 10.0, 15);
  cf::GyroBiasEstimator e(estimator_params(), Vector3d::Zero());
  e.mark_moving(5.0, 5.3);
  e.add(r.readings);
  EXPECT_GE(e.state().windows_marked_moving, 2u);
  EXPECT_LE(e.state().windows_marked_moving, 3u);
  EXPECT_EQ(e.state().stationary_periods, 2u);
  EXPECT_EQ(e.state().last_window, cf::ZuptWindow::kStationary);
}

// Turning on the spot at 0.01 rad/s (0.6 deg/s, constant: gyro and accelerometer look like white noise about
// constant means) is not a stand: the gyro's mean is outside the gate of the prior. Gyro-only detection as well.
TEST(FusionGyroBias, RotatingOnTheSpotIsNotStationary) {
  for (const bool require_accel : {true, false}) {
    SCOPED_TRACE(require_accel);
    sim::ImuModel imu({}, Eigen::Isometry3d::Identity(), 7);
    cf::GyroBiasParams p = estimator_params();
    p.zupt_require_accel = require_accel;
    cf::GyroBiasEstimator e(p, Vector3d::Zero());
    for (int k = 0; k < 4000; ++k) {
      sim::BaseState st;
      st.t_s = k / 200.0;
      st.omega_base_radps = Vector3d(0.0, 0.0, 0.01);
      st.T_world_base.linear() = rz(0.01 * st.t_s);
      const sim::ImuSample s = imu.measure(st);
      e.add({s.t_s, s.angular_velocity_radps, require_accel, s.linear_acceleration_mps2});
    }
    EXPECT_EQ(e.state().windows_stationary, 0u);
    EXPECT_GE(e.state().windows_moving, 95u);
    EXPECT_TRUE(e.state().last_failed_tests & cf::kGyroLevel);
    EXPECT_FALSE(e.state().estimated);
  }
}

// The field_row motion: 0.1 m/s, stops of 2 s at sites 0.4 m apart (1 s ramps). Each stop gives one stationary
// period, and each period starts updating the estimate while the robot is at a stop (the creep of a ramp's end
// is within the stop's time here); the estimate ends within 4 of its standard errors of the true bias.
TEST(FusionGyroBias, StopsOfTheFieldRowAreFoundAndOnlyThey) {
  sim::TrajectoryParams tp = driving(3);
  tp.start_x_m = -1.0;
  for (int i = 0; i < 6; ++i) {
    tp.stop_x_m.push_back(-0.65 + 0.4 * i);
    tp.stop_dwell_s.push_back(2.0);
  }
  const sim::Trajectory traj(tp);
  const Recorded r = record(traj, 0.0, traj.stop_arrival_s(5) + 4.0, 11);
  cf::GyroBiasEstimator e(estimator_params(), Vector3d::Zero());
  std::size_t periods = 0;
  for (const auto& x : r.readings) {
    e.add(x);
    if (e.state().stationary_periods != periods) {
      periods = e.state().stationary_periods;
      bool in_a_stop = false;  // the window just used ended at most one held window (0.2 s) before x
      for (std::size_t i = 0; i < tp.stop_x_m.size(); ++i) {
        const double t0 = traj.stop_arrival_s(i);
        in_a_stop = in_a_stop || (x.stamp_s >= t0 && x.stamp_s <= t0 + tp.stop_dwell_s[i] + 0.45);
      }
      EXPECT_TRUE(in_a_stop) << "a period started updating at " << x.stamp_s << " s";
    }
  }
  const cf::GyroBiasState& s = e.state();
  EXPECT_EQ(s.stationary_periods, 6u);
  EXPECT_GE(s.windows_used, 30u);  // ~10 windows per 2 s stop, less the edges
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(std::abs(s.bias_rad_s[i] - r.truth.back().gyro_bias_radps[i]), 4.0 * s.standard_error_rad_s[i]) << i;
  }
}

// Bias random walk 10x the default (2e-4 rad/s^2/sqrt(Hz), about 1.5e-3 rad/s per minute): standing for two
// minutes, the estimate follows the current bias within 4 of its standard errors at every 10 s, where a mean of
// all stationary windows (no forgetting: random walk 0 in the estimator) falls behind by far more.
TEST(FusionGyroBias, BiasRandomWalkIsFollowed) {
  sim::ImuParams ip;
  ip.gyro_bias_random_walk_radps2_rthz = 2e-4;
  const Recorded r = record(sim::Trajectory(standing()), 0.0, 120.0, 5, ip);
  cf::GyroBiasEstimator follow(estimator_params(ip), Vector3d::Zero());
  cf::GyroBiasParams no_forgetting = estimator_params(ip);
  no_forgetting.gyro_bias_random_walk_rad_s2_rthz = 0.0;
  cf::GyroBiasEstimator mean(no_forgetting, Vector3d::Zero());
  double sq_follow = 0.0, sq_mean = 0.0;
  for (std::size_t k = 0; k < r.readings.size(); ++k) {
    follow.add(r.readings[k]);
    mean.add(r.readings[k]);
    if (k > 0 && k % 2000 == 0) {
      for (int i = 0; i < 3; ++i) {
        const double b = r.truth[k].gyro_bias_radps[i];
        EXPECT_LT(std::abs(follow.bias_rad_s()[i] - b), 4.0 * follow.state().standard_error_rad_s[i]) << k << " " << i;
        sq_follow += std::pow(follow.bias_rad_s()[i] - b, 2);
        sq_mean += std::pow(mean.bias_rad_s()[i] - b, 2);
      }
    }
  }
  EXPECT_GT(sq_mean, 4.0 * sq_follow);  // RMS error more than twice the filter's
  // Steady state of the filter: P = q N (continuous time), the standard error sqrt(q N).
  const double q = ip.gyro_bias_random_walk_radps2_rthz, n = ip.gyro_noise_density_radps_rthz;
  EXPECT_NEAR(follow.state().standard_error_rad_s.z(), std::sqrt(q * n), 0.3 * std::sqrt(q * n));
}

// Between stops the standard error grows with the walk: after 30 s without a stationary window its variance is
// the last one plus q^2 * 30 s.
TEST(FusionGyroBias, StandardErrorGrowsWithTheWalkWhileMoving) {
  const Recorded stand = record(sim::Trajectory(standing()), 0.0, 5.0, 9);
  cf::GyroBiasEstimator e(estimator_params(), Vector3d::Zero());
  e.add(stand.readings);
  const double se0 = e.state().standard_error_rad_s.z();
  const double t0 = e.state().estimated ? stand.readings.back().stamp_s : 0.0;
  sim::TrajectoryParams tp = driving(2);
  const Recorded move = record(sim::Trajectory(tp), 5.0, 30.0, 10);
  e.add(move.readings);
  ASSERT_TRUE(e.state().estimated);
  const double q = estimator_params().gyro_bias_random_walk_rad_s2_rthz;
  const double dt = move.readings.back().stamp_s - t0;
  // The last used window ended up to one held and one open window (0.8 s) before the stand's last sample.
  const double se_expected = std::sqrt(se0 * se0 + q * q * dt);
  EXPECT_NEAR(e.state().standard_error_rad_s.z(), se_expected, 0.02 * se_expected);
  EXPECT_GT(e.state().standard_error_rad_s.z(), se0);
}

// The use of it: stand 5 s at a stop, then drive 10 s; the gyro integrated over the drive with the estimate is
// within 4 sigma of the true rotation, sigma the budget of what remains: white noise N^2 T, the estimate's error
// (se T)^2 and the walk q^2 T^3 / 3. With the fixed value 0 the initial bias (1.7e-3 rad/s, 1 deg per 10 s) is
// left in: over 8 seeds its squared errors sum to more than 10x.
TEST(FusionGyroBias, TenSecondsOfYawAfterAStopStayWithinTheRemainingBudget) {
  sim::TrajectoryParams tp = driving(4);
  tp.start_x_m = 0.0;
  tp.stop_x_m = {0.05};
  tp.stop_dwell_s = {5.0};
  const sim::Trajectory traj(tp);
  const double t_stop = traj.stop_arrival_s(0), t_go = t_stop + 5.0, t_end = t_go + 10.0;
  double sq_est = 0.0, sq_fixed = 0.0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE(seed);
    const Recorded r = record(traj, t_stop - 1.0, t_end - t_stop + 1.05, 40 + seed);
    cf::GyroBiasEstimator e(estimator_params(), Vector3d::Zero());
    std::vector<cf::GyroSample> drive;
    for (const auto& x : r.readings) {
      if (x.stamp_s <= t_go) e.add(x);
      if (x.stamp_s >= t_go - 0.01) drive.push_back({x.stamp_s, x.angular_velocity_rad_s});
    }
    ASSERT_TRUE(e.state().estimated);
    // From here the estimator would be fed on; the drive has no stationary window anyway.
    cf::GyroIntegrationParams with_estimate;
    with_estimate.gyro_bias_rad_s = {e.bias_rad_s().x(), e.bias_rad_s().y(), e.bias_rad_s().z()};
    const Quaterniond truth(traj.T_world_base(t_go).linear().transpose() * traj.T_world_base(t_end).linear());
    const double err_est = angle_between(cf::integrate_gyro(drive, t_go, t_end, with_estimate).q_begin_end, truth);
    const double err_fixed = angle_between(cf::integrate_gyro(drive, t_go, t_end, {}).q_begin_end, truth);
    const double T = t_end - t_go, n = estimator_params().gyro_noise_density_rad_s_rthz;
    const double q = estimator_params().gyro_bias_random_walk_rad_s2_rthz;
    const Vector3d& se = e.state().standard_error_rad_s;
    // Per axis variance; the angle of the 3-axis error has E[angle^2] = their sum.
    const double var = 3.0 * (n * n * T + q * q * T * T * T / 3.0) + se.squaredNorm() * T * T;
    EXPECT_LT(err_est, 4.0 * std::sqrt(var)) << "budget " << std::sqrt(var);
    sq_est += err_est * err_est;
    sq_fixed += err_fixed * err_fixed;
  }
  EXPECT_GT(sq_fixed, 10.0 * sq_est);
}

TEST(FusionGyroBias, BadAndRepeatedSamplesAreSkippedAndCounted) {
  const Recorded r = record(sim::Trajectory(standing()), 0.0, 3.0, 12);
  cf::GyroBiasEstimator clean(estimator_params(), Vector3d::Zero());
  clean.add(r.readings);
  cf::GyroBiasEstimator e(estimator_params(), Vector3d::Zero());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < r.readings.size(); ++k) {
    e.add(r.readings[k]);
    if (k % 20 == 0) {
      e.add(r.readings[k]);  // the sample shared by two consecutive slices
      cf::ImuReading bad = r.readings[k];
      bad.stamp_s += 0.001;
      bad.angular_velocity_rad_s.y() = nan;
      e.add(bad);
      bad = r.readings[k];
      bad.stamp_s = nan;
      e.add(bad);
      bad = r.readings[k];
      bad.stamp_s += 0.002;
      bad.specific_force_mps2.x() = std::numeric_limits<double>::infinity();
      e.add(bad);
    }
  }
  EXPECT_EQ(e.state().num_repeated, 30u);
  EXPECT_EQ(e.state().num_non_finite, 90u);
  EXPECT_EQ(e.bias_rad_s(), clean.bias_rad_s());
  EXPECT_TRUE(e.state().estimated);
}

// Slices without accelerometer columns: by default never stationary (counted no_accel); with
// zupt_require_accel false the gyro alone decides, and a standing robot is found.
TEST(FusionGyroBias, WithoutAccelerometerOffByDefaultOrGyroOnly) {
  Recorded r = record(sim::Trajectory(standing()), 0.0, 5.0, 13);
  for (auto& x : r.readings) x.has_accel = false;
  cf::GyroBiasEstimator off(estimator_params(), Vector3d::Zero());
  off.add(r.readings);
  EXPECT_FALSE(off.state().estimated);
  EXPECT_GE(off.state().windows_no_accel, 24u);
  EXPECT_EQ(off.state().last_window, cf::ZuptWindow::kNoAccel);
  cf::GyroBiasParams p = estimator_params();
  p.zupt_require_accel = false;
  cf::GyroBiasEstimator gyro_only(p, Vector3d::Zero());
  gyro_only.add(r.readings);
  EXPECT_TRUE(gyro_only.state().estimated);
  EXPECT_EQ(gyro_only.state().windows_gyro_only, gyro_only.state().windows_stationary);
  const Vector3d err = gyro_only.bias_rad_s() - r.truth.back().gyro_bias_radps;
  for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(err[i]), 4.0 * gyro_only.state().standard_error_rad_s[i]);
}

// A gap in the samples ends the window and the stationary period (nothing is known of the robot meanwhile);
// time going back (restart_stream) keeps the estimate and starts the stream over.
TEST(FusionGyroBias, GapsEndThePeriodAndARestartKeepsTheEstimate) {
  const Recorded r = record(sim::Trajectory(standing()), 0.0, 6.0, 14);
  cf::GyroBiasEstimator e(estimator_params(), Vector3d::Zero());
  for (std::size_t k = 0; k < r.readings.size(); ++k) {
    if (k >= 600 && k < 620) continue;  // 0.1 s missing at 3 s
    e.add(r.readings[k]);
  }
  EXPECT_EQ(e.state().windows_gap, 1u);
  EXPECT_EQ(e.state().stationary_periods, 2u);
  const Vector3d b = e.bias_rad_s();
  const Vector3d sigma = e.state().standard_error_rad_s;  // grown by the random walk since the last used window
  EXPECT_GT(sigma.minCoeff(), 0.0);
  e.restart_stream();
  EXPECT_EQ(e.bias_rad_s(), b);
  e.add(r.readings.front());  // an earlier stamp is accepted after the restart
  EXPECT_EQ(e.state().num_repeated, 0u);
  // The uncertainty the walk added before the restart is kept, not dropped back to the last update's.
  for (int i = 0; i < 3; ++i) EXPECT_GE(e.state().standard_error_rad_s[i], sigma[i] * (1.0 - 1e-12)) << i;
}

TEST(FusionGyroBias, InvalidParametersThrow) {
  cf::GyroBiasParams p;
  p.gyro_bias_mode = "kalman";
  EXPECT_THROW(cf::GyroBiasEstimator(p, Vector3d::Zero()), std::invalid_argument);
  p = {};
  p.zupt_window_s = 0.0;
  EXPECT_THROW(cf::GyroBiasEstimator(p, Vector3d::Zero()), std::invalid_argument);
  p = {};
  p.gyro_noise_density_rad_s_rthz = 0.0;
  EXPECT_THROW(cf::GyroBiasEstimator(p, Vector3d::Zero()), std::invalid_argument);
  EXPECT_THROW(cf::GyroBiasEstimator({}, Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 0)), std::invalid_argument);
}
