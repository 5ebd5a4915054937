// One frame of the fusion stage (DESIGN §5 steps 8-11, paper eqs. 4-20; docs/algorithms/fusion.md,
// "The MotionFusion stage"): the object points of frame t are registered against those of frame t-1 per
// sensor, the gyro is integrated over the same interval, each sensor's rotation is compared with the IMU's,
// and the errors give the confidence weights of the frame's objects and of the fused cloud.
//
// Per frame (process()):
//   1. points: each sensor's points of all objects of the frame (the frame of the points, F: one rig frame
//      for both sensors, e.g. the camera optical frame the screening writes); the depth points are
//      downsampled first (voxel_nearest_downsample, depth_voxel_m: DESIGN §5 step 8), the LiDAR's are not.
//   2. registration per sensor (register_points, RegistrationParams: NDT-LM or PCL's NDT) of this frame's
//      points (source) against the previous frame's (target), from the guess `initial_guess`: "identity", or
//      "imu" (the gyro rotation in F, no translation). Result T_prev_curr in F. The first frame, a frame whose
//      stamp is not after the previous one (the previous is forgotten: time_reset), and a frame more than
//      max_interval_s after it (gap) have no registration.
//   3. gyro (integrate_gyro, GyroIntegrationParams) over [previous stamp, stamp], rotated into F with
//      R_F_imu (rotate_into_frame).
//   4. per sensor: available = its registration converged (status ok; degenerate counts only with
//      accept_degenerate) and the gyro integrated (status ok); rotation error = angle of R_imu^T R_reg
//      (rotation_error_rad), its rotation vector reported as well.
//   5. weights (compute_fusion_weights, FusionWeightsParams) from each available sensor's rotation error — this
//      frame's, or with error_window_frames n > 1 the mean of its last n available frames' (weight_error_rad;
//      forgotten at a time reset): the frame's, and per object: an object with no
//      point of a sensor does not use that sensor (the other gets 1); noise_model evaluates the sensors'
//      error models at the object's range = |centroid of its points in F| per sensor (F's origin: the
//      LiDAR's range is taken from the same origin, a few cm off the LiDAR's own); object_noise_model
//      (object_noise.hpp) uses each sensor's sigma of its mean over the object: the depth camera's from
//      the object's (full, not downsampled) depth points, the LiDAR's from the object's disagreement with
//      the depth camera over its last history_window_frames frames (objects followed by ObjectHistory with the
//      gyro's rotation over the interval and no translation, within history_gate_m; forgotten at a time reset). There a sensor takes
//      part wherever it has points of the object (its sigma needs no registration), and the IMU agreement
//      factors apply only when both sensors' registrations were compared with the gyro. The frame's own
//      weights (step 6) use noise_model's per-point models (no history for a whole frame).
//   6. the frame's motion in F: translation w_L t_L + w_D t_D of the available registrations (frame
//      weights), rotation the gyro's (or, without it, the registration of the larger weight).
//   7. the fused cloud: per object fuse_clouds(LiDAR points, downsampled depth points, object weights),
//      each point with its weight, sensor and object id.
// Nothing here throws for bad data: non-finite points are skipped (counted in the registration results),
// failures are states. Parameters are validated at construction (std::invalid_argument).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cornfusion/common/base_binder.hpp"
#include "cornfusion/fusion/confidence_fusion.hpp"
#include "cornfusion/fusion/gyro_integration.hpp"
#include "cornfusion/fusion/ndt.hpp"
#include "cornfusion/fusion/object_noise.hpp"
#include "cornfusion/fusion/voxel_nearest.hpp"

namespace cornfusion::fusion {

/// The registration's, the gyro's and the weights' parameters (same names and constraints) plus the stage's.
struct MotionFusionParams : RegistrationParams, FusionWeightsParams, GyroIntegrationParams {
  double depth_voxel_m = 0.01;          ///< voxel edge of the depth points' voxel-nearest downsampling [m]
  std::string initial_guess = "identity";  ///< "identity" | "imu"
  double max_interval_s = 1.0;          ///< a longer interval to the previous frame: no registration (gap) [s]
  bool accept_degenerate = false;       ///< a degenerate registration counts as available
  int error_window_frames = 1;          ///< weights from the mean rotation error of the last n frames per sensor
  int history_window_frames = 10;       ///< object_noise_model: frames of an object's LiDAR-depth disagreement
  int history_min_frames = 3;           ///< object_noise_model: fewer frames: the LiDAR's per-point sigma
  double history_gate_m = 0.05;         ///< object_noise_model: largest centroid step of a followed object [m]
  int history_max_missed_frames = 5;    ///< object_noise_model: an object unseen longer is forgotten

  template <typename B>
  static void describe(B& p) {
    using P = MotionFusionParams;
    common::describe_base<P, RegistrationParams>(p);
    common::describe_base<P, FusionWeightsParams>(p);
    common::describe_base<P, GyroIntegrationParams>(p);
    p.field("depth_voxel_m", &P::depth_voxel_m, "voxel edge of the depth points' downsampling [m]")
        .greater_than(0.0).max(10.0);
    p.field("initial_guess", &P::initial_guess, "registration start: identity, or the gyro rotation")
        .choices({"identity", "imu"});
    p.field("max_interval_s", &P::max_interval_s, "longer gaps between frames are not registered [s]")
        .greater_than(0.0).max(3600.0);
    p.field("accept_degenerate", &P::accept_degenerate, "a degenerate registration still gives the sensor a weight");
    p.field("error_window_frames", &P::error_window_frames,
            "weights from each sensor's mean rotation error over its last n available frames (1 = this frame's, the paper)")
        .range(1, 10000);
    p.field("history_window_frames", &P::history_window_frames,
            "object_noise_model: frames of an object's LiDAR-depth disagreement giving the LiDAR's sigma").range(1, 10000);
    p.field("history_min_frames", &P::history_min_frames,
            "object_noise_model: with fewer frames the LiDAR gets its per-point sigma").range(1, 10000);
    p.field("history_gate_m", &P::history_gate_m,
            "object_noise_model: largest centroid step of an object between frames (after the motion) [m]")
        .greater_than(0.0).max(10.0);
    p.field("history_max_missed_frames", &P::history_max_missed_frames,
            "object_noise_model: frames an object may be unseen before its history is forgotten").range(0, 10000);
  }
};

/// @throws std::invalid_argument naming the field when a declaration of describe() is violated.
void validate(const MotionFusionParams& params);

/// One object of a frame: its points per sensor, in the frame F of the frame's points.
struct FusionObject {
  uint32_t id = 0;
  std::vector<Eigen::Vector3d> lidar_m;
  std::vector<Eigen::Vector3d> depth_m;
};

struct FusionFrame {
  double stamp_s = 0.0;
  std::vector<FusionObject> objects;
  std::vector<GyroSample> gyro;         ///< IMU frame, absolute stamps; may cover more than the interval
  bool imu_extrinsics_known = false;    ///< R_frame_imu is valid
  Eigen::Matrix3d R_frame_imu = Eigen::Matrix3d::Identity();  ///< rotation F <- IMU frame
  /// The gyro bias for this frame's interval (e.g. the stage's GyroBiasEstimator); none: gyro_bias_rad_s.
  std::optional<Eigen::Vector3d> gyro_bias_rad_s;
};

enum class SensorState {
  kAvailable,       ///< registered (status ok, or degenerate with accept_degenerate) and the gyro integrated
  kNoPrevious,      ///< first frame, after a time reset or a gap
  kMissing,         ///< no points of this sensor in this or the previous frame
  kFailed,          ///< registration ran and did not converge / too few points / no overlap / degenerate
  kNoGyro,          ///< registered, but no gyro rotation to compare with
};
/// "available", "no_previous", "missing", "failed", "no_gyro".
const char* to_string(SensorState state) noexcept;

struct SensorMotionResult {
  SensorState state = SensorState::kNoPrevious;
  std::optional<RegistrationResult> registration;  ///< when it ran
  std::size_t num_points = 0;                      ///< this frame's points of the sensor (depth: downsampled)
  double rotation_error_rad = kNaN;                ///< angle of R_imu^T R_reg (registration and gyro present)
  double weight_error_rad = kNaN;                  ///< what the weights used: mean over error_window_frames
  Eigen::Vector3d rotation_error_vector_rad = Eigen::Vector3d::Constant(kNaN);  ///< its rotation vector
  double weight = 0.0;                             ///< the frame's weight of the sensor
};

struct ObjectWeightResult {
  uint32_t id = 0;
  FusionWeights weights;
  // object_noise_model only (else 0 / NaN):
  uint64_t track = 0;                 ///< ObjectHistory's track of the object (0: not followed)
  std::size_t history_frames = 0;     ///< frames of disagreement history behind lidar_sigma_m
  double lidar_sigma_m = kNaN;        ///< sigma of the LiDAR's mean over the object used for the weights
  double depth_sigma_m = kNaN;        ///< sigma of the depth camera's mean over the object
};

struct FusedPoint {
  Eigen::Vector3d point_m;  ///< in F
  double weight = 0.0;      ///< the object's points' weights sum to 1
  uint8_t sensor = 0;       ///< 0 = LiDAR, 1 = depth camera
  uint32_t object_id = 0;
};

enum class MotionState { kRegistered, kRotationOnly, kMissing };

struct FrameFusionResult {
  bool has_previous = false;
  double previous_stamp_s = kNaN;
  bool time_reset = false;              ///< the stamp was not after the previous frame's
  bool gap = false;                     ///< more than max_interval_s after the previous frame
  std::optional<GyroIntegration> gyro;  ///< when there was a previous frame and gyro samples were given
  Eigen::Quaterniond q_imu_in_frame = Eigen::Quaterniond::Identity();  ///< the gyro rotation in F
  SensorMotionResult lidar, depth;
  FusionWeights frame_weights;          ///< kNone without any available sensor
  std::vector<ObjectWeightResult> objects;  ///< in input order
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();  ///< T_prev_curr of F (step 6)
  MotionState motion_state = MotionState::kMissing;
  std::vector<FusedPoint> fused_cloud;
  std::size_t num_non_finite_points = 0;  ///< input points skipped (both sensors)
};

class FrameFusion {
 public:
  /// @throws std::invalid_argument as validate().
  explicit FrameFusion(MotionFusionParams params);

  /// One frame (see the file comment); remembers its points as the next frame's target.
  FrameFusionResult process(const FusionFrame& frame);
  /// Forgets the previous frame (and the sensors' error windows).
  void reset();

  const MotionFusionParams& params() const noexcept { return params_; }

 private:
  /// Appends an available sensor's error to its window and sets its weight_error_rad to the window's mean.
  void window_error(SensorMotionResult& sensor, std::deque<double>& history) const;
  /// Step 5 per object for object_noise_model: the sensors' object sigmas, the history, the weights.
  void object_noise_weights(const FusionFrame& frame, const std::vector<std::vector<Eigen::Vector3d>>& lidar_per_object,
                            FrameFusionResult& out);

  MotionFusionParams params_;
  std::optional<double> previous_stamp_s_;
  std::vector<Eigen::Vector3d> previous_lidar_, previous_depth_;
  std::deque<double> lidar_errors_, depth_errors_;  ///< the last error_window_frames available errors
  ObjectHistory object_history_;  ///< object_noise_model's objects followed over frames
};

}  // namespace cornfusion::fusion
