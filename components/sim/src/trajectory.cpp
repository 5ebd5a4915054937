#include "cornfusion/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "cornfusion/sim/rig.hpp"
#include "sensor_detail.hpp"

namespace cornfusion::sim {

namespace {
constexpr const char* kTraj = "TrajectoryParams";
}  // namespace

Trajectory::Trajectory(const TrajectoryParams& p) : params_(p) {
  detail::require_non_negative(kTraj, "speed_mps", p.speed_mps);
  detail::require_finite(kTraj, "start_x_m", p.start_x_m);
  detail::require_finite(kTraj, "lateral_y_m", p.lateral_y_m);
  detail::require_finite(kTraj, "base_height_m", p.base_height_m);
  detail::require_positive(kTraj, "ramp_time_s", p.ramp_time_s);
  detail::require_non_negative(kTraj, "roll_amplitude_deg", p.roll_amplitude_deg);
  detail::require_non_negative(kTraj, "pitch_amplitude_deg", p.pitch_amplitude_deg);
  detail::require_non_negative(kTraj, "yaw_amplitude_deg", p.yaw_amplitude_deg);
  detail::require_non_negative(kTraj, "heave_amplitude_m", p.heave_amplitude_m);
  detail::require_positive(kTraj, "wobble_min_wavelength_m", p.wobble_min_wavelength_m);
  detail::require_positive(kTraj, "wobble_max_wavelength_m", p.wobble_max_wavelength_m);
  if (p.wobble_max_wavelength_m < p.wobble_min_wavelength_m) {
    detail::throw_bad_param(kTraj, "wobble_max_wavelength_m", "must be >= wobble_min_wavelength_m", p.wobble_max_wavelength_m);
  }
  if (p.wobble_components < 1) detail::throw_bad_param(kTraj, "wobble_components", "must be >= 1", p.wobble_components);
  if (p.stop_dwell_s.size() != p.stop_x_m.size()) {
    detail::throw_bad_param(kTraj, "stop_dwell_s", "must have as many entries as stop_x_m",
                            static_cast<double>(p.stop_dwell_s.size()));
  }
  for (double d : p.stop_dwell_s) detail::require_non_negative(kTraj, "stop_dwell_s", d);
  for (double x : p.stop_x_m) detail::require_finite(kTraj, "stop_x_m", x);

  // ---- speed profile
  const double v = p.speed_mps;
  const double T = p.ramp_time_s;
  const double ramp_m = 0.5 * v * T;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (v == 0.0) {
    segments_.push_back({Segment::kDwell, 0.0, kInf, 0.0});
  } else {
    double t = 0.0;
    double s = 0.0;
    for (std::size_t i = 0; i < p.stop_x_m.size(); ++i) {
      const double s_stop = p.stop_x_m[i] - p.start_x_m;
      const double cruise_m = s_stop - ramp_m - s;
      if (cruise_m < -1e-9) {
        detail::throw_bad_param(kTraj, "stop_x_m",
                                i == 0 ? "first site must be >= speed_mps * ramp_time_s / 2 ahead of start_x_m"
                                       : "sites must be strictly increasing and >= speed_mps * ramp_time_s apart",
                                p.stop_x_m[i]);
      }
      const double cruise_s = std::max(0.0, cruise_m) / v;
      segments_.push_back({Segment::kCruise, t, cruise_s, s});
      t += cruise_s;
      s = s_stop - ramp_m;
      segments_.push_back({Segment::kDecel, t, T, s});
      t += T;
      s = s_stop;
      segments_.push_back({Segment::kDwell, t, p.stop_dwell_s[i], s});
      t += p.stop_dwell_s[i];
      segments_.push_back({Segment::kAccel, t, T, s});
      t += T;
      s += ramp_m;
    }
    segments_.push_back({Segment::kCruise, t, kInf, s});
  }

  // ---- wobble
  std::mt19937_64 rng(p.seed);
  auto draw = [&](std::vector<Wave>& w) {
    w.resize(static_cast<std::size_t>(p.wobble_components));
    double sum = 0.0;
    for (Wave& c : w) {
      const double lambda =
          p.wobble_min_wavelength_m + (p.wobble_max_wavelength_m - p.wobble_min_wavelength_m) * detail::uniform01(rng);
      c.k_radpm = 2.0 * detail::kPi / lambda;
      c.phase_rad = 2.0 * detail::kPi * detail::uniform01(rng);
      c.weight = 0.5 + detail::uniform01(rng);
      sum += c.weight;
    }
    for (Wave& c : w) c.weight /= sum;
  };
  draw(roll_);
  draw(pitch_);
  draw(yaw_);
  draw(heave_);
}

double Trajectory::stop_arrival_s(std::size_t i) const {
  // Segments per stop: cruise, decel, dwell, accel (after the v == 0 special case, which has no stops).
  const std::size_t k = 4 * i + 2;
  if (params_.speed_mps == 0.0 || k >= segments_.size()) {
    detail::throw_bad_param(kTraj, "stop_x_m", "has no site with this index", static_cast<double>(i));
  }
  return segments_[k].t0_s;
}

void Trajectory::profile(double t, double& s, double& v, double& a) const {
  // The last segment whose start is <= t (the first one for t before it).
  auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                             [](double tt, const Segment& seg) { return tt < seg.t0_s; });
  const Segment& seg = it == segments_.begin() ? segments_.front() : *(it - 1);
  const double tau = t - seg.t0_s;
  const double V = params_.speed_mps;
  const double T = params_.ramp_time_s;
  const double w = detail::kPi / T;
  switch (seg.kind) {
    case Segment::kCruise:
      s = seg.s0_m + V * tau;
      v = V;
      a = 0.0;
      return;
    case Segment::kDwell:
      s = seg.s0_m;
      v = 0.0;
      a = 0.0;
      return;
    case Segment::kDecel:
      s = seg.s0_m + 0.5 * V * (tau + std::sin(w * tau) / w);
      v = 0.5 * V * (1.0 + std::cos(w * tau));
      a = -0.5 * V * w * std::sin(w * tau);
      return;
    case Segment::kAccel:
      s = seg.s0_m + 0.5 * V * (tau - std::sin(w * tau) / w);
      v = 0.5 * V * (1.0 - std::cos(w * tau));
      a = 0.5 * V * w * std::sin(w * tau);
      return;
  }
}

void Trajectory::wave(const std::vector<Wave>& w, double amplitude, double s, double& f, double& df, double& ddf) {
  f = df = ddf = 0.0;
  for (const Wave& c : w) {
    const double arg = c.k_radpm * s + c.phase_rad;
    const double sn = std::sin(arg);
    const double cs = std::cos(arg);
    f += c.weight * sn;
    df += c.weight * c.k_radpm * cs;
    ddf -= c.weight * c.k_radpm * c.k_radpm * sn;
  }
  f *= amplitude;
  df *= amplitude;
  ddf *= amplitude;
}

double Trajectory::wave_integral(const std::vector<Wave>& w, double amplitude, double s) {
  double sum = 0.0;
  for (const Wave& c : w) sum += c.weight / c.k_radpm * (std::cos(c.phase_rad) - std::cos(c.k_radpm * s + c.phase_rad));
  return amplitude * sum;
}

BaseState Trajectory::state(double t_s) const {
  double s = 0.0, sd = 0.0, sdd = 0.0;
  profile(t_s, s, sd, sdd);
  const double A_roll = detail::deg_to_rad(params_.roll_amplitude_deg);
  const double A_pitch = detail::deg_to_rad(params_.pitch_amplitude_deg);
  const double A_yaw = detail::deg_to_rad(params_.yaw_amplitude_deg);
  double ph, ph1, ph2, th, th1, th2, ps, ps1, ps2, h, h1, h2;
  wave(roll_, A_roll, s, ph, ph1, ph2);
  wave(pitch_, A_pitch, s, th, th1, th2);
  wave(yaw_, A_yaw, s, ps, ps1, ps2);
  wave(heave_, params_.heave_amplitude_m, s, h, h1, h2);

  // Time derivatives through s(t): f_dot = f' s_dot, f_ddot = f'' s_dot^2 + f' s_ddot.
  const double phd = ph1 * sd, phdd = ph2 * sd * sd + ph1 * sdd;
  const double thd = th1 * sd, thdd = th2 * sd * sd + th1 * sdd;
  const double psd = ps1 * sd, psdd = ps2 * sd * sd + ps1 * sdd;

  BaseState st;
  st.t_s = t_s;
  st.distance_m = s;
  st.T_world_base.linear() = rotation_from_rpy(ph, th, ps);
  st.T_world_base.translation() = Eigen::Vector3d(params_.start_x_m + s,
                                                  params_.lateral_y_m + wave_integral(yaw_, A_yaw, s),
                                                  params_.base_height_m + h);
  st.v_world_mps = Eigen::Vector3d(sd, ps * sd, h1 * sd);
  st.a_world_mps2 = Eigen::Vector3d(sdd, ps1 * sd * sd + ps * sdd, h2 * sd * sd + h1 * sdd);

  // Body rates of R = Rz(psi) Ry(theta) Rx(phi) and their derivatives.
  const double sph = std::sin(ph), cph = std::cos(ph), sth = std::sin(th), cth = std::cos(th);
  st.omega_base_radps = Eigen::Vector3d(phd - psd * sth,                      //
                                        thd * cph + psd * cth * sph,          //
                                        -thd * sph + psd * cth * cph);
  st.alpha_base_radps2 = Eigen::Vector3d(
      phdd - psdd * sth - psd * thd * cth,
      thdd * cph - thd * phd * sph + psdd * cth * sph - psd * thd * sth * sph + psd * phd * cth * cph,
      -thdd * sph - thd * phd * cph + psdd * cth * cph - psd * thd * sth * cph - psd * phd * cth * sph);
  return st;
}

}  // namespace cornfusion::sim
