#include "cornfusion/fusion/gyro_integration.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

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

// ---- gyro bias ------------------------------------------------------------------------------------

void validate(const GyroBiasParams& params) { common::validate_params(params, "GyroBiasParams"); }

const char* to_string(ZuptWindow w) noexcept {
  switch (w) {
    case ZuptWindow::kStationary: return "stationary";
    case ZuptWindow::kMoving: return "moving";
    case ZuptWindow::kTooFewSamples: return "too_few_samples";
    case ZuptWindow::kGap: return "gap";
    case ZuptWindow::kNoAccel: return "no_accel";
  }
  return "unknown";
}

namespace {

constexpr std::size_t kMinWindowSamples = 8;

/// Per-axis mean, sample variance and the means of the two halves of one column of a window.
struct ColumnStats {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), variance = Eigen::Vector3d::Zero();
  Eigen::Vector3d first_half = Eigen::Vector3d::Zero(), second_half = Eigen::Vector3d::Zero();
};

template <typename Get>
ColumnStats column_stats(const std::vector<ImuReading>& s, Get get) {
  ColumnStats c;
  const std::size_t n = s.size(), n1 = n / 2;
  for (std::size_t i = 0; i < n; ++i) {
    c.mean += get(s[i]);
    (i < n1 ? c.first_half : c.second_half) += get(s[i]);
  }
  c.mean /= static_cast<double>(n);
  c.first_half /= static_cast<double>(n1);
  c.second_half /= static_cast<double>(n - n1);
  for (const auto& x : s) c.variance += (get(x) - c.mean).cwiseAbs2();
  c.variance /= static_cast<double>(n - 1);
  return c;
}

/// The spread and trend tests of one column against white noise of per-sample variance sigma2.
uint32_t noise_tests(const ColumnStats& c, double sigma2, std::size_t n, double z, uint32_t spread_bit,
                     uint32_t trend_bit) {
  const std::size_t n1 = n / 2, n2 = n - n1;
  // (n-1) s^2 / sigma^2 is chi-square with n-1 degrees of freedom: mean n-1, sd sqrt(2 (n-1)).
  const double spread_max = sigma2 * (1.0 + z * std::sqrt(2.0 / static_cast<double>(n - 1)));
  const double trend_max = z * std::sqrt(sigma2 * (1.0 / static_cast<double>(n1) + 1.0 / static_cast<double>(n2)));
  uint32_t failed = 0;
  if ((c.variance.array() > spread_max).any()) failed |= spread_bit;
  if (((c.second_half - c.first_half).array().abs() > trend_max).any()) failed |= trend_bit;
  return failed;
}

}  // namespace

GyroBiasEstimator::GyroBiasEstimator(GyroBiasParams params, const Eigen::Vector3d& initial_bias_rad_s)
    : params_(std::move(params)) {
  validate(params_);
  if (!initial_bias_rad_s.allFinite()) throw std::invalid_argument("GyroBiasEstimator: non-finite initial bias");
  state_.bias_rad_s = initial_bias_rad_s;
  variance_ = Eigen::Vector3d::Constant(params_.gyro_bias_prior_sigma_rad_s * params_.gyro_bias_prior_sigma_rad_s);
  state_.standard_error_rad_s = variance_.cwiseSqrt();
}

Eigen::Vector3d GyroBiasEstimator::variance_at(double t_s) const {
  const double q = params_.gyro_bias_random_walk_rad_s2_rthz;
  return variance_ + Eigen::Vector3d::Constant(q * q * std::max(0.0, t_s - t_variance_s_));
}

void GyroBiasEstimator::add(const ImuReading& x) {
  if (!std::isfinite(x.stamp_s) || !x.angular_velocity_rad_s.allFinite() ||
      (x.has_accel && !x.specific_force_mps2.allFinite())) {
    ++state_.num_non_finite;
    return;
  }
  if (have_newest_ && !(x.stamp_s > newest_s_)) {
    ++state_.num_repeated;
    return;
  }
  if (!time_anchored_) {
    t_variance_s_ = x.stamp_s;
    time_anchored_ = true;
  }
  if (have_newest_ && x.stamp_s - newest_s_ > params_.zupt_max_sample_gap_s) {
    // The open window is cut short and nothing is known of the robot in the gap: the period ends too.
    if (!open_.empty()) {
      ++state_.windows_gap;
      state_.last_window = ZuptWindow::kGap;
      state_.stationary = false;
    }
    open_.clear();
    end_period();
  } else if (!open_.empty() && x.stamp_s >= open_.front().stamp_s + params_.zupt_window_s) {
    close_window();
  }
  open_.push_back(x);
  newest_s_ = x.stamp_s;
  have_newest_ = true;
  state_.standard_error_rad_s = variance_at(newest_s_).cwiseSqrt();
}

void GyroBiasEstimator::mark_moving(double t_begin_s, double t_end_s) {
  if (!std::isfinite(t_begin_s) || !std::isfinite(t_end_s) || t_end_s < t_begin_s) return;
  moving_.emplace_back(t_begin_s, t_end_s);
  while (moving_.size() > 1000) moving_.pop_front();  // bounded (given without samples)
}

void GyroBiasEstimator::restart_stream() {
  // The bias walked on until the newest sample: keep that uncertainty (the next sample anchors time anew).
  if (time_anchored_ && have_newest_) variance_ = variance_at(newest_s_);
  open_.clear();
  moving_.clear();
  end_period();
  have_newest_ = false;
  time_anchored_ = false;
  state_.stationary = false;
}

void GyroBiasEstimator::end_period() {
  held_.clear();
  run_length_ = 0;
  run_gyro_ = {};
  run_accel_ = {};
  period_used_ = false;
}

ZuptWindow GyroBiasEstimator::test(Measurement& m, uint32_t& failed) {
  failed = 0;
  const std::size_t n = open_.size();
  const double span = n > 0 ? open_.back().stamp_s - open_.front().stamp_s : 0.0;
  if (n < kMinWindowSamples || !(span > 0.0)) return ZuptWindow::kTooFewSamples;
  const bool with_accel = std::all_of(open_.begin(), open_.end(), [](const ImuReading& r) { return r.has_accel; });
  if (!with_accel && params_.zupt_require_accel) return ZuptWindow::kNoAccel;
  // Discrete white noise of density N at rate r: per-sample variance N^2 r.
  const double rate_hz = static_cast<double>(n - 1) / span;
  const double z = params_.zupt_gate_sigma;
  const double sg2 = params_.gyro_noise_density_rad_s_rthz * params_.gyro_noise_density_rad_s_rthz * rate_hz;
  const ColumnStats g = column_stats(open_, [](const ImuReading& r) -> const Eigen::Vector3d& { return r.angular_velocity_rad_s; });
  failed |= noise_tests(g, sg2, n, z, kGyroSpread, kGyroTrend);
  m.gyro_mean_rad_s = g.mean;
  m.gyro_sample_variance = sg2;
  m.n = n;
  m.t_end_s = open_.back().stamp_s;
  // The mean against the estimate: their difference has the variance of both.
  const Eigen::Array3d level_max = z * (variance_at(m.t_end_s).array() + sg2 / static_cast<double>(n)).sqrt();
  if (((g.mean - state_.bias_rad_s).array().abs() > level_max).any()) failed |= kGyroLevel;
  m.with_accel = with_accel;
  if (with_accel) {
    const double sa2 = params_.accel_noise_density_mps2_rthz * params_.accel_noise_density_mps2_rthz * rate_hz;
    const ColumnStats a = column_stats(open_, [](const ImuReading& r) -> const Eigen::Vector3d& { return r.specific_force_mps2; });
    failed |= noise_tests(a, sa2, n, z, kAccelSpread, kAccelTrend);
    if (std::abs(a.mean.norm() - params_.gravity_mps2) > params_.zupt_accel_norm_tolerance_mps2) failed |= kAccelNorm;
    m.accel_mean_mps2 = a.mean;
    m.accel_sample_variance = sa2;
  } else {
    ++state_.windows_gyro_only;
  }
  return failed == 0 ? ZuptWindow::kStationary : ZuptWindow::kMoving;
}

bool GyroBiasEstimator::drifts(const Trend& run, double n, double t_mid, const Eigen::Vector3d& mean,
                               double sample_variance, double z) {
  if (run.sn <= 0.0) return false;
  // Independent samples: the variances of the two means add.
  const Eigen::Vector3d run_mean = run.sm / run.sn;
  if (((mean - run_mean).array().abs() > z * std::sqrt(sample_variance * (1.0 / n + 1.0 / run.sn))).any()) return true;
  Trend with = run;
  with.add(n, t_mid, mean);
  const double d = with.stt - with.st * with.st / with.sn;  // n-weighted sum of squared time deviations
  if (!(d > 0.0)) return false;
  const Eigen::Vector3d slope = (with.stm - with.st / with.sn * with.sm) / d;
  return (slope.array().abs() > z * std::sqrt(sample_variance / d)).any();
}

uint32_t GyroBiasEstimator::period_tests(const Measurement& m) const {
  if (run_length_ == 0) return 0;
  const double z = params_.zupt_gate_sigma;
  const double n = static_cast<double>(m.n);
  const double t_mid = 0.5 * (m.t_begin_s + m.t_end_s) - run_start_s_;
  uint32_t failed = 0;
  if (drifts(run_gyro_, n, t_mid, m.gyro_mean_rad_s, m.gyro_sample_variance, z)) failed |= kGyroDrift;
  if (m.with_accel && drifts(run_accel_, n, t_mid, m.accel_mean_mps2, m.accel_sample_variance, z)) failed |= kAccelDrift;
  // The period's mean with this window against the estimate.
  const double N = run_gyro_.sn + n;
  const Eigen::Vector3d period_gyro = (run_gyro_.sm + n * m.gyro_mean_rad_s) / N;
  const Eigen::Array3d level_max = z * (variance_at(m.t_end_s).array() + m.gyro_sample_variance / N).sqrt();
  if (((period_gyro - state_.bias_rad_s).array().abs() > level_max).any()) failed |= kPeriodLevel;
  return failed;
}

void GyroBiasEstimator::close_window() {
  Measurement m;
  uint32_t failed = 0;
  ZuptWindow r = test(m, failed);
  m.t_begin_s = open_.front().stamp_s;
  open_.clear();
  if (r == ZuptWindow::kStationary) {
    failed |= period_tests(m);
    const bool marked = std::any_of(moving_.begin(), moving_.end(), [&](const std::pair<double, double>& iv) {
      return m.t_end_s > iv.first && m.t_begin_s <= iv.second;
    });
    if (marked) {
      if (failed == 0) ++state_.windows_marked_moving;
      failed |= kExternal;
    }
    if (failed != 0) r = ZuptWindow::kMoving;
  }
  while (!moving_.empty() && moving_.front().second < m.t_end_s) moving_.pop_front();
  state_.last_window = r;
  state_.stationary = r == ZuptWindow::kStationary;
  switch (r) {
    case ZuptWindow::kStationary: ++state_.windows_stationary; break;
    case ZuptWindow::kMoving: ++state_.windows_moving; state_.last_failed_tests = failed; break;
    case ZuptWindow::kTooFewSamples: ++state_.windows_too_few; break;
    case ZuptWindow::kGap: ++state_.windows_gap; break;
    case ZuptWindow::kNoAccel: ++state_.windows_no_accel; break;
  }
  if (r != ZuptWindow::kStationary) {
    end_period();
    return;
  }
  if (run_length_ == 0) run_start_s_ = m.t_begin_s;
  ++run_length_;
  const double t_mid = 0.5 * (m.t_begin_s + m.t_end_s) - run_start_s_;
  run_gyro_.add(static_cast<double>(m.n), t_mid, m.gyro_mean_rad_s);
  if (m.with_accel) run_accel_.add(static_cast<double>(m.n), t_mid, m.accel_mean_mps2);
  // The first zupt_edge_windows of a period are dropped; once it lasted zupt_min_period_s the others are
  // used as soon as as many stationary windows follow them (so the last ones of the period are dropped too).
  const auto edge = static_cast<std::size_t>(params_.zupt_edge_windows);
  if (static_cast<std::size_t>(run_length_) <= edge) return;
  held_.push_back(m);
  if (m.t_end_s - run_start_s_ < params_.zupt_min_period_s) return;
  while (held_.size() > edge) {
    use(held_.front());
    held_.pop_front();
  }
}

void GyroBiasEstimator::use(const Measurement& m) {
  const Eigen::Vector3d P = variance_at(m.t_end_s);
  const double R = m.gyro_sample_variance / static_cast<double>(m.n);
  const Eigen::Vector3d K = (P.array() / (P.array() + R)).matrix();
  state_.bias_rad_s += K.cwiseProduct(m.gyro_mean_rad_s - state_.bias_rad_s);
  variance_ = (Eigen::Vector3d::Ones() - K).cwiseProduct(P);
  t_variance_s_ = std::max(t_variance_s_, m.t_end_s);
  state_.estimated = true;
  ++state_.windows_used;
  state_.samples_used += m.n;
  if (!period_used_) {
    ++state_.stationary_periods;
    period_used_ = true;
  }
}

}  // namespace cornfusion::fusion
