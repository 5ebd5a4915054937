// The robot's motion along the inter-row: base_link drives along world +x at a cruise speed, slows to
// a stop at each measurement site, dwells, and speeds up again; the terrain makes it roll, pitch, yaw
// and heave. Everything is analytic (positions, velocities, accelerations, body rates and their
// derivatives), so the IMU model differentiates nothing numerically.
//
// Speed profile over the distance travelled s(t): cruise at v; a stop is a raised-cosine ramp
// v(tau) = v (1 + cos(pi tau / T)) / 2 over ramp_time_s = T (covering v T / 2, acceleration continuous
// and zero at both ends), a dwell at rest, and the mirrored ramp back to v. Before t = 0 the robot
// cruises (so t < 0 is defined too).
// Wobble: roll, pitch, yaw and heave are functions of s (the terrain is fixed in the field, so a
// standing robot does not wobble): A * sum_i w_i sin(2 pi s / lambda_i + phi_i) with seeded
// wavelengths in [min, max] wavelength, phases, and weights w_i > 0 summing to 1 (|angle| <= A).
// The path follows the yaw to first order: y(s) = lateral_y_m + integral_0^s yaw(s') ds'.
// Pose: T_world_base = Translation(start_x + s, y(s), base_height + heave(s)) * Rz(yaw) Ry(pitch) Rx(roll).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace cornfusion::sim {

struct TrajectoryParams {
  double speed_mps = 0.1;             ///< cruise speed (paper: 0.1 m/s); 0 = standing still at start_x_m
  double start_x_m = 0.0;             ///< world x of base_link at t = 0
  double lateral_y_m = 0.0;           ///< world y of the inter-row centre line
  double base_height_m = 0.0;         ///< world z of base_link (on the ground under the robot)
  std::vector<double> stop_x_m;       ///< measurement sites (world x, strictly increasing, ahead of start)
  std::vector<double> stop_dwell_s;   ///< dwell at each site (same length as stop_x_m)
  double ramp_time_s = 1.0;           ///< duration of a stop's deceleration (and of the start again)
  double roll_amplitude_deg = 1.0;    ///< bounds |roll|
  double pitch_amplitude_deg = 1.0;
  double yaw_amplitude_deg = 0.5;
  double heave_amplitude_m = 0.005;
  double wobble_min_wavelength_m = 0.3;
  double wobble_max_wavelength_m = 2.0;
  int wobble_components = 3;          ///< sinusoids per axis
  uint64_t seed = 1;                  ///< draws the wobble's wavelengths, phases and weights
};

/// The true state of base_link at one instant.
struct BaseState {
  double t_s = 0.0;
  Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_world_mps = Eigen::Vector3d::Zero();        ///< velocity of the base_link origin, world axes
  Eigen::Vector3d a_world_mps2 = Eigen::Vector3d::Zero();       ///< its acceleration, world axes
  Eigen::Vector3d omega_base_radps = Eigen::Vector3d::Zero();   ///< angular velocity, base_link axes
  Eigen::Vector3d alpha_base_radps2 = Eigen::Vector3d::Zero();  ///< its time derivative, base_link axes
  double distance_m = 0.0;                                      ///< travelled since t = 0 (negative before)
};

class Trajectory {
 public:
  /// @throws std::invalid_argument naming the field: negative speed or amplitudes, ramp_time_s <= 0,
  ///         stop_x_m not strictly increasing or too close together / to the start for the ramps
  ///         (sites need >= speed * ramp_time_s between them, the first >= speed * ramp_time_s / 2
  ///         ahead of start_x_m), stop_dwell_s of another length or negative, wavelengths not
  ///         0 < min <= max, wobble_components < 1.
  explicit Trajectory(const TrajectoryParams& params);

  const TrajectoryParams& params() const { return params_; }
  BaseState state(double t_s) const;
  Eigen::Isometry3d T_world_base(double t_s) const { return state(t_s).T_world_base; }
  /// Time at which the robot reaches the stop at site `i` (start of its dwell). @pre i < stop_x_m.size().
  double stop_arrival_s(std::size_t i) const;

 private:
  struct Wave {
    double k_radpm = 0.0;  ///< 2 pi / wavelength
    double phase_rad = 0.0;
    double weight = 0.0;
  };
  struct Segment {
    enum Kind { kCruise, kDecel, kDwell, kAccel } kind = kCruise;
    double t0_s = 0.0;
    double duration_s = 0.0;  ///< infinite for the last cruise
    double s0_m = 0.0;
  };
  /// s, ds/dt, d2s/dt2 at time t.
  void profile(double t_s, double& s, double& v, double& a) const;
  /// A wobble channel and its first two derivatives with respect to s.
  static void wave(const std::vector<Wave>& w, double amplitude, double s, double& f, double& df, double& ddf);
  static double wave_integral(const std::vector<Wave>& w, double amplitude, double s);

  TrajectoryParams params_;
  std::vector<Segment> segments_;
  std::vector<Wave> roll_, pitch_, yaw_, heave_;
};

}  // namespace cornfusion::sim
