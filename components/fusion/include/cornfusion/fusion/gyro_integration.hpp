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
//
// The bias (GyroBiasEstimator, docs/algorithms/fusion.md "Gyro bias"): estimated from the IMU's own samples
// while the robot stands. The sample stream is cut into windows of zupt_window_s. Every test compares a
// statistic with what white noise of the given densities gives, gate zupt_gate_sigma standard deviations:
//   window:  per axis of gyro and accelerometer, the sample variance and the difference of the means of the
//            window's two halves; |mean specific force| within zupt_accel_norm_tolerance_mps2 of gravity; the
//            gyro mean against the current estimate (its variance plus the window mean's);
//   period:  consecutive stationary windows form a period; each window's gyro and accelerometer means against
//            the period's means so far, and the least-squares slope of the period's window means (a standing
//            IMU sees one bias and one gravity vector: a tilting or slowly turning body drifts away), and the
//            period's gyro mean against the estimate.
// A window failing a test is moving and ends the period. A period's windows update the estimate once it has
// lasted zupt_min_period_s, except its first and last zupt_edge_windows (the end and the start of a ramp
// move slowly). Update, per axis, a scalar Kalman filter on a random-walk bias: between updates the variance
// grows by (random walk density)^2 dt, a window of n samples at rate r measures with variance N^2 r / n,
// b <- b + K (mean - b), K = P / (P + R), P <- (1 - K) P — a running mean over the stationary windows whose
// forgetting follows the bias random walk. Before the first window: the fixed gyro_bias_rad_s, prior sigma.
// Limit: constant velocity without rotation looks like a stand to an IMU (such windows measure the bias as
// well); a slow turn at constant speed is caught only by the gates on the gyro mean. Evidence of motion from
// elsewhere (mark_moving(): the stage gives its registrations' translation) vetoes windows.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <utility>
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

/// The gyro bias: fixed, or estimated from stationary windows (file comment). Noise defaults: the simulator's
/// BMI088-class IMU (components/sim imu.hpp).
struct GyroBiasParams {
  std::string gyro_bias_mode = "estimate_stationary";  ///< "fixed" (gyro_bias_rad_s) | "estimate_stationary"
  double zupt_window_s = 0.2;                ///< length of a detection window [s]
  double zupt_min_period_s = 1.5;            ///< a stationary period counts once it lasted this long [s]
  double zupt_gate_sigma = 4.0;              ///< every detection test's gate, in standard deviations of its statistic
  int zupt_edge_windows = 1;                 ///< stationary windows dropped at each end of a stationary period
  double zupt_max_sample_gap_s = 0.02;       ///< samples further apart end the window and the stationary period [s]
  bool zupt_require_accel = true;            ///< windows without accelerometer columns are never stationary
  double zupt_accel_norm_tolerance_mps2 = 0.15;  ///< | |mean specific force| - gravity | at rest [m/s^2]
  double gravity_mps2 = 9.80665;             ///< |g| [m/s^2]
  double gyro_noise_density_rad_s_rthz = 2.4e-4;    ///< white noise [rad/s/sqrt(Hz)]
  double accel_noise_density_mps2_rthz = 1.9e-3;    ///< white noise [m/s^2/sqrt(Hz)]
  double gyro_bias_prior_sigma_rad_s = 1.7e-3;      ///< per axis, of gyro_bias_rad_s before any estimate [rad/s]
  double gyro_bias_random_walk_rad_s2_rthz = 2.0e-5;  ///< bias random walk [rad/s^2/sqrt(Hz)]

  template <typename B>
  static void describe(B& p) {
    using P = GyroBiasParams;
    p.field("gyro_bias_mode", &P::gyro_bias_mode,
            "gyro bias: fixed (gyro_bias_rad_s), or estimated while the IMU shows the robot standing")
        .choices({"fixed", "estimate_stationary"});
    p.field("zupt_window_s", &P::zupt_window_s, "stationary detection window [s]").range(0.05, 10.0);
    p.field("zupt_min_period_s", &P::zupt_min_period_s, "a stationary period updates the bias once it lasted this long [s]")
        .range(0.0, 100.0);
    p.field("zupt_gate_sigma", &P::zupt_gate_sigma, "detection tests' gate in standard deviations of each statistic")
        .range(1.0, 100.0);
    p.field("zupt_edge_windows", &P::zupt_edge_windows, "stationary windows dropped at each end of a stationary period")
        .range(0, 100);
    p.field("zupt_max_sample_gap_s", &P::zupt_max_sample_gap_s, "a longer gap between IMU samples ends the window [s]")
        .greater_than(0.0).max(10.0);
    p.field("zupt_require_accel", &P::zupt_require_accel,
            "windows without accelerometer samples are never stationary (false: gyro-only detection)");
    p.field("zupt_accel_norm_tolerance_mps2", &P::zupt_accel_norm_tolerance_mps2,
            "at rest the norm of the mean specific force is within this of gravity [m/s^2]").greater_than(0.0).max(10.0);
    p.field("gravity_mps2", &P::gravity_mps2, "magnitude of gravity [m/s^2]").range(1.0, 20.0);
    p.field("gyro_noise_density_rad_s_rthz", &P::gyro_noise_density_rad_s_rthz, "gyro white noise [rad/s/sqrt(Hz)]")
        .greater_than(0.0).max(1.0);
    p.field("accel_noise_density_mps2_rthz", &P::accel_noise_density_mps2_rthz,
            "accelerometer white noise [m/s^2/sqrt(Hz)]").greater_than(0.0).max(10.0);
    p.field("gyro_bias_prior_sigma_rad_s", &P::gyro_bias_prior_sigma_rad_s,
            "standard deviation of gyro_bias_rad_s per axis before any estimate [rad/s]").greater_than(0.0).max(10.0);
    p.field("gyro_bias_random_walk_rad_s2_rthz", &P::gyro_bias_random_walk_rad_s2_rthz,
            "gyro bias random walk [rad/s^2/sqrt(Hz)]").range(0.0, 1.0);
  }
};

/// @throws std::invalid_argument naming the field when a declaration of describe() is violated.
void validate(const GyroBiasParams& params);

/// One IMU sample for the bias estimator: the gyro, and the accelerometer where the input has it.
struct ImuReading {
  double stamp_s = 0.0;                                              ///< [s]
  Eigen::Vector3d angular_velocity_rad_s = Eigen::Vector3d::Zero();  ///< IMU frame
  bool has_accel = false;                                            ///< specific_force_mps2 is measured
  Eigen::Vector3d specific_force_mps2 = Eigen::Vector3d::Zero();     ///< IMU frame
};

/// What a closed window was found to be.
enum class ZuptWindow {
  kStationary,
  kMoving,          ///< a test failed (ZuptTests says which)
  kTooFewSamples,   ///< fewer than 8 samples (or all at one instant): no statistics
  kGap,             ///< a sample gap over zupt_max_sample_gap_s cut it short
  kNoAccel,         ///< a sample without accelerometer while zupt_require_accel
};
/// "stationary", "moving", "too_few_samples", "gap", "no_accel".
const char* to_string(ZuptWindow w) noexcept;

/// Bit per failed test of a moving window.
enum ZuptTest : uint32_t {
  kGyroSpread = 1u << 0,   ///< gyro sample variance above white noise
  kGyroTrend = 1u << 1,    ///< gyro means of the window's halves differ
  kGyroLevel = 1u << 2,    ///< gyro mean away from the bias estimate
  kAccelSpread = 1u << 3,
  kAccelTrend = 1u << 4,
  kAccelNorm = 1u << 5,    ///< |mean specific force| away from gravity
  kGyroDrift = 1u << 6,    ///< gyro mean away from the period's
  kAccelDrift = 1u << 7,   ///< accelerometer mean away from the period's
  kPeriodLevel = 1u << 8,  ///< the period's gyro mean away from the bias estimate
  kExternal = 1u << 9,     ///< overlaps an interval given to mark_moving()
};

/// The estimator's state and counters (since construction).
struct GyroBiasState {
  Eigen::Vector3d bias_rad_s = Eigen::Vector3d::Zero();         ///< estimate, IMU frame
  Eigen::Vector3d standard_error_rad_s = Eigen::Vector3d::Zero();  ///< per axis, at the newest sample
  bool estimated = false;          ///< at least one window used (else: the fixed value and the prior)
  bool stationary = false;         ///< the newest closed window was stationary
  ZuptWindow last_window = ZuptWindow::kTooFewSamples;
  uint32_t last_failed_tests = 0;  ///< ZuptTest bits of the newest moving window
  std::size_t windows_stationary = 0, windows_moving = 0, windows_too_few = 0, windows_gap = 0, windows_no_accel = 0;
  std::size_t windows_gyro_only = 0;   ///< tested without accelerometer (zupt_require_accel false)
  std::size_t windows_used = 0;        ///< stationary windows that updated the estimate
  std::size_t windows_marked_moving = 0;  ///< moving by mark_moving() only (the IMU's tests passed)
  std::size_t samples_used = 0;        ///< their samples
  std::size_t stationary_periods = 0;  ///< runs of stationary windows that updated the estimate
  std::size_t num_non_finite = 0;      ///< samples skipped: non-finite stamp, rate, or (has_accel) force
  std::size_t num_repeated = 0;        ///< samples skipped: stamp not after the newest one (overlapping slices)
};

/// Zero-velocity detection and gyro bias estimation on an IMU sample stream (file comment).
class GyroBiasEstimator {
 public:
  /// `initial_bias_rad_s`: the estimate before the first stationary window (e.g. gyro_bias_rad_s).
  /// @throws std::invalid_argument as validate(), or for a non-finite initial bias.
  GyroBiasEstimator(GyroBiasParams params, const Eigen::Vector3d& initial_bias_rad_s);

  /// Feeds one sample. Samples must come in stamp order: one not after the newest is skipped (num_repeated),
  /// a non-finite one too (num_non_finite).
  void add(const ImuReading& sample);
  void add(const std::vector<ImuReading>& samples) {
    for (const auto& s : samples) add(s);
  }
  /// The stream starts over (time went back): the open window, the stationary period and the newest stamp
  /// are forgotten; the estimate is kept.
  void restart_stream();
  /// Evidence from outside the IMU that the robot moved during [t_begin_s, t_end_s] (e.g. a registration's
  /// translation): a window that has samples after t_begin_s and at or before t_end_s is moving (kExternal).
  /// Give it before the interval's samples; a window closed before is not revisited.
  void mark_moving(double t_begin_s, double t_end_s);

  const GyroBiasState& state() const noexcept { return state_; }
  const Eigen::Vector3d& bias_rad_s() const noexcept { return state_.bias_rad_s; }
  const GyroBiasParams& params() const noexcept { return params_; }

 private:
  /// A stationary window's measurement of the bias.
  struct Measurement {
    Eigen::Vector3d gyro_mean_rad_s = Eigen::Vector3d::Zero();
    Eigen::Vector3d accel_mean_mps2 = Eigen::Vector3d::Zero();
    bool with_accel = false;
    double gyro_sample_variance = 0.0;   ///< per axis, white noise per sample: N_g^2 rate
    double accel_sample_variance = 0.0;
    std::size_t n = 0;
    double t_begin_s = 0.0, t_end_s = 0.0;
  };
  /// n-weighted sums of the window means of a period against time (mean and least-squares slope).
  struct Trend {
    double sn = 0.0, st = 0.0, stt = 0.0;
    Eigen::Vector3d sm = Eigen::Vector3d::Zero(), stm = Eigen::Vector3d::Zero();
    void add(double n, double t, const Eigen::Vector3d& mean) {
      sn += n;
      st += n * t;
      stt += n * t * t;
      sm += n * mean;
      stm += n * t * mean;
    }
  };
  void close_window();
  ZuptWindow test(Measurement& m, uint32_t& failed);
  uint32_t period_tests(const Measurement& m) const;
  /// The window's mean against the period's so far, and the slope of the period's means with the window.
  static bool drifts(const Trend& run, double n, double t_mid, const Eigen::Vector3d& mean, double sample_variance,
                     double z);
  void use(const Measurement& m);
  Eigen::Vector3d variance_at(double t_s) const;
  void end_period();

  GyroBiasParams params_;
  GyroBiasState state_;
  Eigen::Vector3d variance_;            ///< of the estimate, at t_variance_s_
  double t_variance_s_ = 0.0;
  bool time_anchored_ = false;          ///< t_variance_s_ set (first sample, or first after restart_stream())
  bool have_newest_ = false;
  double newest_s_ = 0.0;
  std::vector<ImuReading> open_;        ///< the window being filled
  int run_length_ = 0;                  ///< stationary windows in the current period
  double run_start_s_ = 0.0;            ///< its first window's first sample
  Trend run_gyro_, run_accel_;          ///< its windows (run_accel_: those with accelerometer)
  bool period_used_ = false;            ///< the current period updated the estimate
  std::deque<Measurement> held_;        ///< the period's windows not used yet
  std::deque<std::pair<double, double>> moving_;  ///< mark_moving() intervals that may overlap open windows
};

}  // namespace cornfusion::fusion
