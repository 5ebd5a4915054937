// One simulated run: a scenario's field, its Embree scene, the rig, the robot's motion and the three
// sensors, stepped by sim time. The FieldSimulator component publishes what this produces; the render
// tool (`corn sim render`) and the benchmarks call it directly.
//
// Scenarios (DESIGN §6, the paper's experiments; the numbers live in config/scenarios/*.yaml):
//   drive               the robot drives the inter-row, no stops (make run's default input)
//   field_row           a row section; the robot stops at `sites` measurement sites site_spacing_m apart,
//                       plants numbered along the inter-row so that site k sees plants 2k-1 .. 2k+6 (paper §3.4)
//   lab_ranging_points  one corn model beside the robot's line; stops at sites_x_m (paper Fig. 15)
//   lab_leaf_curl       one plant, a static robot; a gripper holds a leaf's tip and turns it about the midrib
//                       and moves it along the stalk through the poses of Table 1, for each leaf of
//                       curl_leaf_nodes (one experimental group per leaf)
//   turntable           one plant with sheathed leaves (its stalk is seen in segments) in front of a static
//                       robot, turned about its base by turntable_step_deg per step (paper §3.3)
//   dense_leaves        close plants with long, wide leaves overlapping in the view; the robot drives
// Timeline: a scenario ends after its last stop / pose / step (end_time_s()); `drive` and `dense_leaves` never
// end by themselves (duration_s bounds every scenario).
//
// Randomness: every random stream is derived from `seed` (field, wobble, IMU, light) or from (seed, frame
// index) (camera and LiDAR noise), so a camera frame or LiDAR sweep can be produced on its own and the same
// seed gives bit-identical output. The IMU is sequential (its biases walk): imu() must be called in order.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cornfusion/ranging/object_range.hpp"
#include "cornfusion/sim/camera.hpp"
#include "cornfusion/sim/field.hpp"
#include "cornfusion/sim/imu.hpp"
#include "cornfusion/sim/lidar.hpp"
#include "cornfusion/sim/mesh.hpp"
#include "cornfusion/sim/rig.hpp"
#include "cornfusion/sim/trajectory.hpp"

namespace cornfusion::sim {

class EmbreeScene;

/// Every knob of a run, flat, so a launch or parameter file sets it by name. describe() declares them for the
/// runtime (types, ranges, descriptions; checks over several fields). The timing fields are read by the
/// component that paces the run, not by Simulation.
struct SimulationParams {
  int64_t seed = 1;
  std::string scenario = "drive";
  // ---- timing (component) ---------------------------------------------------------------------------------
  bool free_running = false;
  double rate_scale = 1.0;
  double duration_s = 0.0;
  double start_time_s = 0.0;
  double start_delay_s = 0.5;
  bool exit_at_end = false;
  std::string lockstep_topic;       ///< free-running: wait for this std_msgs/Header topic to acknowledge each frame
  double lockstep_timeout_s = 10.0;
  double camera_rate_hz = 30.0;
  double lidar_rate_hz = 10.0;
  double imu_rate_hz = 200.0;
  // ---- field ---------------------------------------------------------------------------------------------
  int rows_per_side = 2;
  int plants_per_row = 25;
  double row_spacing_m = 0.6;
  double plant_spacing_m = 0.4;
  double plant_jitter_along_m = 0.04;
  double plant_jitter_across_m = 0.02;
  double first_plant_x_m = 0.0;
  double single_plant_y_m = 0.30;
  std::vector<double> stalk_height_m = {1.0, 1.5};
  std::vector<double> stalk_base_diameter_m = {0.020, 0.030};
  double stalk_tilt_max_deg = 6.0;
  std::vector<double> internode_length_m = {0.12, 0.20};
  std::vector<double> leaf_length_m = {0.45, 0.85};
  std::vector<double> leaf_max_width_m = {0.05, 0.09};
  std::vector<double> leaf_plane_azimuth_deg = {-40.0, 40.0};
  std::vector<double> leaf_curl_deg = {0.0, 90.0};
  std::vector<double> leaf_droop_deg = {0.0, 45.0};
  std::vector<double> sheath_fraction = {0.0, 0.0};
  double soil_unevenness_m = 0.015;
  double soil_ridge_height_m = 0.02;
  double soil_clod_density_per_m2 = 8.0;
  double soil_margin_m = 0.5;
  // ---- robot ---------------------------------------------------------------------------------------------
  double speed_mps = 0.1;
  double start_x_m = -0.3;
  double lateral_y_m = 0.0;
  std::vector<double> sites_x_m;    ///< stops (world x of base_link), in visit order
  std::vector<int64_t> site_ids;    ///< the number of each stop in GroundTruth.site (default 1, 2, ...)
  int sites = 0;                    ///< field_row: this many sites, site_spacing_m apart (overrides sites_x_m)
  double site_spacing_m = 0.4;
  double first_site_x_m = -0.65;
  double site_dwell_s = 2.0;
  double wobble_roll_deg = 1.0;
  double wobble_pitch_deg = 1.0;
  double wobble_yaw_deg = 0.5;
  double wobble_heave_m = 0.005;
  // ---- lab_leaf_curl / turntable --------------------------------------------------------------------------
  std::vector<double> curl_rotation_deg = {-90, -75, -60, -45, -30, -15, 0, 15, 30, 45, 60, 75, 90};
  std::vector<double> curl_translation_m = {-0.09, -0.075, -0.05, -0.045, -0.03, -0.015, 0.0,
                                            0.015, 0.03, 0.045, 0.06, 0.075, 0.09};
  std::vector<int64_t> curl_leaf_nodes = {1, 2, 3};  ///< one group per leaf (node index, 0 = lowest)
  double curl_grip_fraction = 0.45;  ///< the gripped part: the last this fraction of the leaf's length
  double pose_dwell_s = 1.0;
  double turntable_step_deg = 5.0;
  int turntable_steps = 72;
  // ---- rig (config/rig.yaml) -----------------------------------------------------------------------------
  std::vector<double> lidar_xyz_m = {0.10, 0.0, 0.46};
  std::vector<double> lidar_rpy_deg = {0.0, 0.0, 0.0};
  std::vector<double> camera_xyz_m = {0.20, 0.0, 0.38};
  std::vector<double> camera_rpy_deg = {0.0, 10.0, 0.0};  ///< pitch > 0 = looking down
  std::vector<double> imu_xyz_m = {0.0, 0.0, 0.30};
  std::vector<double> imu_rpy_deg = {0.0, 0.0, 0.0};
  std::vector<double> calib_error_xyz_m = {0.0, 0.0, 0.0};   ///< added to the published camera extrinsics
  std::vector<double> calib_error_rpy_deg = {0.0, 0.0, 0.0};
  // ---- sensors -------------------------------------------------------------------------------------------
  int camera_width = 640;
  int camera_height = 480;
  double camera_hfov_deg = 69.4;
  double camera_vfov_deg = 42.5;
  double depth_rms_k_per_m = 0.01;
  double depth_min_m = 0.3;
  double depth_correlated_fraction = 0.5;
  int depth_correlation_px = 32;
  bool camera_shadows = true;
  bool camera_stand_ins = true;  ///< the camera's raster draws far objects' stand-ins (sub-pixel; EmbreeScene)
  double sun_irradiance = 1.0;
  double ambient = 0.35;
  bool lighting_changes = true;
  double lidar_horizontal_resolution_deg = 0.2;
  double lidar_vertical_fov_deg = 30.0;
  double lidar_near_accuracy_m = 0.05;
  double lidar_far_accuracy_m = 0.02;
  double lidar_ring_bias_fraction = 0.5;
  double gyro_noise_density_radps_rthz = 2.4e-4;
  // ---- ground truth --------------------------------------------------------------------------------------
  bool publish_ground_truth = true;
  int truth_every_n_frames = 3;
  int truth_stride_px = 4;
  double truth_alpha_m = 0.05;
  std::string world_frame = "field";

  template <typename B>
  static void describe(B& p);
};

/// Checks what describe() checks, plus the sensor models' own validation.
/// @throws std::invalid_argument naming the parameter.
void validate(const SimulationParams& p);

/// Where the scenario is at one instant.
struct ScenarioState {
  uint32_t site = 0;      ///< the site the robot dwells at (GroundTruth.site; 0 = moving / none)
  uint32_t step = 0;      ///< turntable step or gripper pose, 1-based (0 = none)
  uint32_t group = 0;     ///< lab_leaf_curl: the experimental group (leaf), 1-based
  double turntable_rad = 0.0;
  double curl_rotation_rad = 0.0;
  double curl_translation_m = 0.0;
  bool operator==(const ScenarioState& o) const {
    return site == o.site && step == o.step && group == o.group && turntable_rad == o.turntable_rad &&
           curl_rotation_rad == o.curl_rotation_rad && curl_translation_m == o.curl_translation_m;
  }
};

/// A camera frame and what was true when it was taken.
struct CameraShot {
  int64_t t_ns = 0;
  Eigen::Isometry3d T_world_base = Eigen::Isometry3d::Identity();
  ScenarioState state;
  RgbdFrame frame;
};

/// The truth of one leaf or stalk in a camera frame: ranged (ranging::range_object, DESIGN §5 step 13) from
/// the noise-free surface the camera sees of it, in base_link.
struct ObjectTruth {
  uint32_t instance_id = 0;
  uint8_t object_class = 0;
  uint32_t plant_id = 0;
  uint32_t visible_pixels = 0;
  ranging::ObjectRange range;
};

/// A LiDAR sweep and the poses it spans.
struct LidarSweep {
  int64_t t_start_ns = 0;
  int64_t t_end_ns = 0;
  Eigen::Isometry3d T_world_base_start = Eigen::Isometry3d::Identity();
  LidarScan scan;
};

class Simulation {
 public:
  static constexpr int64_t kNever = std::numeric_limits<int64_t>::max();

  /// Builds the scenario's field and scene. @throws std::invalid_argument as validate().
  explicit Simulation(const SimulationParams& params);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const SimulationParams& params() const { return p_; }
  const Field& field() const { return field_; }
  const EmbreeScene& scene() const { return *scene_; }
  const Extrinsics& extrinsics() const { return extrinsics_; }
  /// The extrinsics published on /tf_static: extrinsics() with the calibration error applied to the camera.
  const Extrinsics& published_extrinsics() const { return published_; }
  const Trajectory& trajectory() const { return *trajectory_; }
  const RgbdCamera* camera() const { return camera_.get(); }    ///< nullptr when camera_rate_hz = 0
  const SpinningLidar* lidar() const { return lidar_.get(); }   ///< nullptr when lidar_rate_hz = 0
  const ImuModel* imu_model() const { return imu_.get(); }      ///< nullptr when imu_rate_hz = 0
  /// The instance the scenario's experiment is about in state `s`: lab_leaf_curl's gripped leaf; 0 otherwise.
  uint32_t subject_instance_id(const ScenarioState& s) const;

  /// Class (kClassSoil / kClassLeaf / kClassStalk) and plant (0 = none) of an instance id; soil / 0 for unknown ids.
  uint8_t instance_class(uint32_t instance_id) const {
    return instance_id < instance_class_.size() ? instance_class_[instance_id] : kClassSoil;
  }
  uint32_t instance_plant(uint32_t instance_id) const {
    return instance_id < instance_plant_.size() ? instance_plant_[instance_id] : 0;
  }

  /// Instant of camera frame / IMU sample k, and the start of LiDAR sweep k [ns after the start]; kNever if off.
  int64_t camera_time_ns(int64_t k) const;
  int64_t imu_time_ns(int64_t k) const;
  int64_t lidar_start_ns(int64_t k) const;
  /// When the scenario is over [ns]: after its last dwell (and duration_s, if set); kNever if never.
  int64_t end_ns() const;

  ScenarioState state_at(double t_s) const;
  Illumination illumination(double t_s) const;

  /// Camera frame k (the scene is first put into the scenario's state at its instant).
  CameraShot camera_frame(int64_t k);
  /// LiDAR sweep k (the scene as at the sweep's start).
  LidarSweep lidar_sweep(int64_t k);
  /// The truth of every leaf and stalk visible in `shot` (at least 3 pixels), by instance id: the pixels of
  /// its instance in the noise-free depth image, every truth_stride_px-th pixel in both directions (all of
  /// them for visible_pixels), back-projected into base_link and ranged with alpha = truth_alpha_m, viewing
  /// origin the base_link origin (distances are base_link x, as the pipeline reports them).
  std::vector<ObjectTruth> object_truth(const CameraShot& shot) const;

  /// IMU sample k. @pre called for k = 0, 1, 2, ... in order (the biases walk).
  ImuSample imu_sample(int64_t k);

 private:
  void apply_state(const ScenarioState& s);

  SimulationParams p_;
  Field field_;
  std::vector<TriangleMesh> meshes_;  ///< as built (the turntable / gripper start from these)
  std::unique_ptr<EmbreeScene> scene_;
  Extrinsics extrinsics_;
  Extrinsics published_;
  std::unique_ptr<Trajectory> trajectory_;
  std::unique_ptr<RgbdCamera> camera_;
  std::unique_ptr<SpinningLidar> lidar_;
  std::unique_ptr<ImuModel> imu_;
  std::vector<uint32_t> site_ids_;
  std::vector<uint8_t> instance_class_;   ///< by instance id
  std::vector<uint32_t> instance_plant_;  ///< by instance id
  double light_phase_rad_ = 0.0;
  double cloud_phase_rad_ = 0.0;
  ScenarioState applied_;
  int64_t imu_next_ = 0;
};

// ---- parameter declarations ------------------------------------------------------------------------------
template <typename B>
void SimulationParams::describe(B& p) {
  using P = SimulationParams;
  p.field("seed", &P::seed, "the only source of randomness: field, wobble, sensor noise").min(0);
  p.field("scenario", &P::scenario, "what to simulate (see docs/simulator.md)")
      .choices({"drive", "field_row", "lab_ranging_points", "lab_leaf_curl", "turntable", "dense_leaves"});
  p.field("free_running", &P::free_running, "advance sim time as fast as it computes, ignoring wall time");
  p.field("rate_scale", &P::rate_scale, "sim seconds per wall second when not free-running").range(0.01, 100.0);
  p.field("duration_s", &P::duration_s, "stop after this much sim time [s] (0 = at the scenario's end, or never)")
      .range(0.0, 1e6);
  p.field("start_time_s", &P::start_time_s, "sim time (and stamp) of the first instant [s]").range(0.0, 1e9);
  p.field("start_delay_s", &P::start_delay_s, "wall time to wait before the first message, for subscribers [s]")
      .range(0.0, 60.0);
  p.field("exit_at_end", &P::exit_at_end, "shut the process down when the scenario / duration is over");
  p.field("lockstep_topic", &P::lockstep_topic,
          "free-running only: after each camera frame wait until a std_msgs/Header with its stamp (or later) arrives on "
          "this topic (back-pressure from a consumer, e.g. the Evaluator's /eval/frame_done); empty = off");
  p.field("lockstep_timeout_s", &P::lockstep_timeout_s,
          "wall seconds to wait for a lockstep acknowledgement before going on (counted in lockstep_timeouts)")
      .greater_than(0.0).max(3600.0);
  p.field("camera_rate_hz", &P::camera_rate_hz, "RGB-D frames per sim second (0 = camera off)").range(0.0, 1000.0);
  p.field("lidar_rate_hz", &P::lidar_rate_hz, "LiDAR revolutions per sim second (0 = LiDAR off)").range(0.0, 100.0);
  p.field("imu_rate_hz", &P::imu_rate_hz, "IMU samples per sim second (0 = IMU off)").range(0.0, 10000.0);

  p.field("rows_per_side", &P::rows_per_side, "corn rows on each side of the robot's inter-row").range(1, 20);
  p.field("plants_per_row", &P::plants_per_row, "plants in every row").range(1, 10000);
  p.field("row_spacing_m", &P::row_spacing_m, "distance between neighbouring rows [m]").greater_than(0.0).max(5.0);
  p.field("plant_spacing_m", &P::plant_spacing_m, "nominal distance between plants of a row [m]").greater_than(0.0).max(5.0);
  p.field("plant_jitter_along_m", &P::plant_jitter_along_m, "sigma of a plant's along-row position error [m]").range(0.0, 1.0);
  p.field("plant_jitter_across_m", &P::plant_jitter_across_m, "sigma of a plant's offset from its row line [m]").range(0.0, 1.0);
  p.field("first_plant_x_m", &P::first_plant_x_m, "world x of the first plant of every row [m]").range(-1000.0, 1000.0);
  p.field("single_plant_y_m", &P::single_plant_y_m, "lab scenarios: the corn model's y [m] (left of the robot > 0)")
      .range(-5.0, 5.0);
  p.field("stalk_height_m", &P::stalk_height_m, "[min, max] modelled stalk length above the soil [m]").greater_than(0.0).max(5.0);
  p.field("stalk_base_diameter_m", &P::stalk_base_diameter_m, "[min, max] stalk diameter at the soil [m]")
      .greater_than(0.0).max(0.2);
  p.field("stalk_tilt_max_deg", &P::stalk_tilt_max_deg, "stalk tilt from vertical, drawn in [0, max] [deg]").range(0.0, 44.0);
  p.field("internode_length_m", &P::internode_length_m, "[min, max] stalk length between leaf nodes [m]")
      .greater_than(0.0).max(2.0);
  p.field("leaf_length_m", &P::leaf_length_m, "[min, max] leaf midrib length [m]").greater_than(0.0).max(3.0);
  p.field("leaf_max_width_m", &P::leaf_max_width_m, "[min, max] leaf width at its widest [m]").greater_than(0.0).max(0.5);
  p.field("leaf_plane_azimuth_deg", &P::leaf_plane_azimuth_deg,
          "[min, max] per plant: azimuth of the leaves' plane, 0 = across the row [deg]").range(-180.0, 180.0);
  p.field("leaf_curl_deg", &P::leaf_curl_deg, "[min, max] rolling of a half-blade, midrib to edge [deg]").range(0.0, 270.0);
  p.field("leaf_droop_deg", &P::leaf_droop_deg, "[min, max] extra tip droop [deg]").range(0.0, 180.0);
  p.field("sheath_fraction", &P::sheath_fraction,
          "[min, max] leaf sheath length as a fraction of the internode above its node (0 = no sheaths)").range(0.0, 0.95);
  p.field("soil_unevenness_m", &P::soil_unevenness_m, "RMS of the soil's low-frequency undulation [m]").range(0.0, 0.5);
  p.field("soil_ridge_height_m", &P::soil_ridge_height_m, "rows raised by this over the inter-row centres [m]").range(-0.5, 0.5);
  p.field("soil_clod_density_per_m2", &P::soil_clod_density_per_m2, "soil clods per square metre").range(0.0, 1000.0);
  p.field("soil_margin_m", &P::soil_margin_m, "the ground extends this far beyond the outer plants [m]").range(0.0, 50.0);

  p.field("speed_mps", &P::speed_mps, "robot cruise speed along the inter-row [m/s] (0 = standing)").range(0.0, 3.0);
  p.field("start_x_m", &P::start_x_m, "world x of base_link at the start [m] (plants start at x = first_plant_x_m)")
      .range(-1000.0, 1000.0);
  p.field("lateral_y_m", &P::lateral_y_m, "world y of the robot's line [m]").range(-5.0, 5.0);
  p.field("sites_x_m", &P::sites_x_m, "measurement sites: world x of base_link where the robot stops, in visit order [m]")
      .range(-1000.0, 1000.0);
  p.field("site_ids", &P::site_ids, "the number of each site in the ground truth (default 1, 2, ...)").range(1, 1e6);
  p.field("sites", &P::sites, "field_row: this many sites site_spacing_m apart from first_site_x_m (replaces sites_x_m)")
      .range(0, 1000);
  p.field("site_spacing_m", &P::site_spacing_m, "field_row: distance between sites [m]").greater_than(0.0).max(100.0);
  p.field("first_site_x_m", &P::first_site_x_m, "field_row: world x of base_link at site 1 [m]").range(-1000.0, 1000.0);
  p.field("site_dwell_s", &P::site_dwell_s, "time standing at each site [s]").range(0.0, 3600.0);
  p.field("wobble_roll_deg", &P::wobble_roll_deg, "terrain roll amplitude [deg]").range(0.0, 20.0);
  p.field("wobble_pitch_deg", &P::wobble_pitch_deg, "terrain pitch amplitude [deg]").range(0.0, 20.0);
  p.field("wobble_yaw_deg", &P::wobble_yaw_deg, "heading wobble amplitude [deg]").range(0.0, 20.0);
  p.field("wobble_heave_m", &P::wobble_heave_m, "terrain heave amplitude [m]").range(0.0, 0.2);

  p.field("curl_rotation_deg", &P::curl_rotation_deg, "lab_leaf_curl: gripper rotation about the midrib per pose [deg]")
      .range(-180.0, 180.0);
  p.field("curl_translation_m", &P::curl_translation_m, "lab_leaf_curl: gripper translation along the stalk per pose [m]")
      .range(-0.5, 0.5);
  p.field("curl_leaf_nodes", &P::curl_leaf_nodes, "lab_leaf_curl: the gripped leaf of each group (node index, 0 = lowest)")
      .range(0, 100);
  p.field("curl_grip_fraction", &P::curl_grip_fraction, "lab_leaf_curl: part of the leaf (from the tip) the gripper moves")
      .greater_than(0.0).max(1.0);
  p.field("pose_dwell_s", &P::pose_dwell_s, "lab_leaf_curl / turntable: time per pose or step [s]").greater_than(0.0).max(3600.0);
  p.field("turntable_step_deg", &P::turntable_step_deg, "turntable: rotation per step [deg]").range(-180.0, 180.0);
  p.field("turntable_steps", &P::turntable_steps, "turntable: number of steps").range(1, 100000);

  p.field("lidar_xyz_m", &P::lidar_xyz_m, "LiDAR position in base_link [m]").range(-10.0, 10.0);
  p.field("lidar_rpy_deg", &P::lidar_rpy_deg, "LiDAR roll, pitch (> 0 = nose down), yaw in base_link [deg]").range(-179.0, 179.0);
  p.field("camera_xyz_m", &P::camera_xyz_m, "camera_link position in base_link [m]").range(-10.0, 10.0);
  p.field("camera_rpy_deg", &P::camera_rpy_deg, "camera roll, pitch (> 0 = looking down), yaw [deg]").range(-179.0, 179.0);
  p.field("imu_xyz_m", &P::imu_xyz_m, "IMU position in base_link [m]").range(-10.0, 10.0);
  p.field("imu_rpy_deg", &P::imu_rpy_deg, "IMU roll, pitch, yaw in base_link [deg]").range(-179.0, 179.0);
  p.field("calib_error_xyz_m", &P::calib_error_xyz_m, "experiments: error added to the published camera position [m]")
      .range(-1.0, 1.0);
  p.field("calib_error_rpy_deg", &P::calib_error_rpy_deg, "experiments: error added to the published camera angles [deg]")
      .range(-45.0, 45.0);

  p.field("camera_width", &P::camera_width, "colour / aligned depth image width [px] (D435: 640)").range(8, 4096);
  p.field("camera_height", &P::camera_height, "colour / aligned depth image height [px] (D435: 480)").range(8, 4096);
  p.field("camera_hfov_deg", &P::camera_hfov_deg, "colour imager horizontal field of view [deg] (D435: 69.4)")
      .greater_than(0.0).less_than(180.0);
  p.field("camera_vfov_deg", &P::camera_vfov_deg, "colour imager vertical field of view [deg] (D435: 42.5)")
      .greater_than(0.0).less_than(180.0);
  p.field("depth_rms_k_per_m", &P::depth_rms_k_per_m, "depth RMS error = k z^2 [1/m]").range(0.0, 1.0);
  p.field("depth_min_m", &P::depth_min_m, "depth invalid below this [m]").range(0.0, 10.0);
  p.field("depth_correlated_fraction", &P::depth_correlated_fraction,
          "share of the depth error variance that is spatially correlated (patches of depth_correlation_px)")
      .range(0.0, 1.0);
  p.field("depth_correlation_px", &P::depth_correlation_px, "cell size of the correlated depth error [px]")
      .range(1, 4096);
  p.field("camera_shadows", &P::camera_shadows, "sun shadows in the colour image");
  p.field("camera_stand_ins", &P::camera_stand_ins,
          "the camera draws coarser stand-ins of far leaves, stalks and soil where they differ by < 0.5 px (false: the "
          "meshes at every distance; the LiDAR always sees the meshes)");
  p.field("sun_irradiance", &P::sun_irradiance, "direct light, relative (0 = indoors)").range(0.0, 10.0);
  p.field("ambient", &P::ambient, "sky / room light, relative").range(0.0, 10.0);
  p.field("lighting_changes", &P::lighting_changes, "exposure drift and clouds over the sun over time");
  p.field("lidar_horizontal_resolution_deg", &P::lidar_horizontal_resolution_deg,
          "azimuth step of the LiDAR columns [deg]; must divide 360").range(0.05, 10.0);
  p.field("lidar_vertical_fov_deg", &P::lidar_vertical_fov_deg, "the 16 rings span this, evenly [deg] (TM16: 30)")
      .greater_than(0.0).less_than(180.0);
  p.field("lidar_near_accuracy_m", &P::lidar_near_accuracy_m, "LiDAR accuracy (2 sigma) below 0.5 m [m] (TM16: 0.05)")
      .range(0.0, 1.0);
  p.field("lidar_far_accuracy_m", &P::lidar_far_accuracy_m, "LiDAR accuracy (2 sigma) from 0.5 m [m] (TM16: 0.02)")
      .range(0.0, 1.0);
  p.field("lidar_ring_bias_fraction", &P::lidar_ring_bias_fraction,
          "share of the LiDAR range error variance that is a fixed bias per laser").range(0.0, 1.0);
  p.field("gyro_noise_density_radps_rthz", &P::gyro_noise_density_radps_rthz,
          "gyro white noise density [rad/s/sqrt(Hz)] (BMI088: 2.4e-4)").range(0.0, 1.0);

  p.field("publish_ground_truth", &P::publish_ground_truth, "publish the /ground_truth/* topics");
  p.field("truth_every_n_frames", &P::truth_every_n_frames,
          "per-object truth with every n-th camera frame while /ground_truth/frame has subscribers (3: 10 Hz, the "
          "LiDAR's rate; 0 = never)").range(0, 1000);
  p.field("truth_stride_px", &P::truth_stride_px, "per-object truth samples the visible surface every n-th pixel").range(1, 64);
  p.field("truth_alpha_m", &P::truth_alpha_m, "alpha-shape radius of the per-object truth hulls [m]").greater_than(0.0).max(10.0);
  p.field("world_frame", &P::world_frame, "frame id of the true robot pose");

  // Checks over several fields: reported at the key named first.
  auto pair = [](const std::vector<double>& v) -> std::string {
    if (v.size() != 2) return "needs [min, max], got " + std::to_string(v.size()) + " values";
    if (v[0] > v[1]) return "min " + std::to_string(v[0]) + " is above max " + std::to_string(v[1]);
    return {};
  };
  auto three = [](const std::vector<double>& v) -> std::string {
    return v.size() == 3 ? std::string() : "needs 3 values, got " + std::to_string(v.size());
  };
  p.check("stalk_height_m", [pair](const P& v) { return pair(v.stalk_height_m); });
  p.check("stalk_base_diameter_m", [pair](const P& v) { return pair(v.stalk_base_diameter_m); });
  p.check("internode_length_m", [pair](const P& v) { return pair(v.internode_length_m); });
  p.check("leaf_length_m", [pair](const P& v) { return pair(v.leaf_length_m); });
  p.check("leaf_max_width_m", [pair](const P& v) { return pair(v.leaf_max_width_m); });
  p.check("leaf_plane_azimuth_deg", [pair](const P& v) { return pair(v.leaf_plane_azimuth_deg); });
  p.check("leaf_curl_deg", [pair](const P& v) { return pair(v.leaf_curl_deg); });
  p.check("leaf_droop_deg", [pair](const P& v) { return pair(v.leaf_droop_deg); });
  p.check("sheath_fraction", [pair](const P& v) { return pair(v.sheath_fraction); });
  p.check("lidar_xyz_m", [three](const P& v) { return three(v.lidar_xyz_m); });
  p.check("lidar_rpy_deg", [three](const P& v) { return three(v.lidar_rpy_deg); });
  p.check("camera_xyz_m", [three](const P& v) { return three(v.camera_xyz_m); });
  p.check("camera_rpy_deg", [three](const P& v) { return three(v.camera_rpy_deg); });
  p.check("imu_xyz_m", [three](const P& v) { return three(v.imu_xyz_m); });
  p.check("imu_rpy_deg", [three](const P& v) { return three(v.imu_rpy_deg); });
  p.check("calib_error_xyz_m", [three](const P& v) { return three(v.calib_error_xyz_m); });
  p.check("calib_error_rpy_deg", [three](const P& v) { return three(v.calib_error_rpy_deg); });
  p.check("plant_jitter_along_m", [](const P& v) -> std::string {
    return 4.0 * v.plant_jitter_along_m < v.plant_spacing_m ? "" : "must be < plant_spacing_m / 4 (plants could swap)";
  });
  p.check("plant_jitter_across_m", [](const P& v) -> std::string {
    return 4.0 * v.plant_jitter_across_m < v.row_spacing_m ? "" : "must be < row_spacing_m / 4";
  });
  p.check("site_ids", [](const P& v) -> std::string {
    return v.site_ids.empty() || v.site_ids.size() == v.sites_x_m.size()
               ? ""
               : "needs one id per entry of sites_x_m (" + std::to_string(v.sites_x_m.size()) + "), got " +
                     std::to_string(v.site_ids.size());
  });
  p.check("sites_x_m", [](const P& v) -> std::string {
    for (std::size_t i = 0; i < v.sites_x_m.size(); ++i) {
      const double before = i == 0 ? v.start_x_m : v.sites_x_m[i - 1];
      if (!(v.sites_x_m[i] > before)) {
        return "must increase along the drive, starting ahead of start_x_m; entry " + std::to_string(i) + " is not";
      }
    }
    return {};
  });
  p.check("curl_translation_m", [](const P& v) -> std::string {
    return v.curl_translation_m.size() == v.curl_rotation_deg.size()
               ? ""
               : "needs one entry per curl_rotation_deg pose (" + std::to_string(v.curl_rotation_deg.size()) + ")";
  });
  p.check("lidar_horizontal_resolution_deg", [](const P& v) -> std::string {
    const double n = 360.0 / v.lidar_horizontal_resolution_deg;
    return std::abs(n - static_cast<double>(static_cast<int64_t>(n + 0.5))) < 1e-6 ? "" : "must divide 360 into whole columns";
  });
}

}  // namespace cornfusion::sim
