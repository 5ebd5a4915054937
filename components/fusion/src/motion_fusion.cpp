#include "cornfusion/fusion/motion_fusion.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "cornfusion/common/param_validator.hpp"

namespace cornfusion::fusion {

void validate(const MotionFusionParams& params) { common::validate_params(params, "MotionFusionParams"); }

const char* to_string(SensorState state) noexcept {
  switch (state) {
    case SensorState::kAvailable: return "available";
    case SensorState::kNoPrevious: return "no_previous";
    case SensorState::kMissing: return "missing";
    case SensorState::kFailed: return "failed";
    case SensorState::kNoGyro: return "no_gyro";
  }
  return "?";
}

namespace {

using Points = std::vector<Eigen::Vector3d>;

/// The finite points of `in` appended to `out`; returns how many were skipped.
std::size_t append_finite(const Points& in, Points& out) {
  std::size_t skipped = 0;
  for (const auto& p : in) {
    if (p.allFinite()) {
      out.push_back(p);
    } else {
      ++skipped;
    }
  }
  return skipped;
}

/// The mean of the finite points, or NaN for none.
Eigen::Vector3d finite_centroid(const Points& points) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    s += p;
    ++n;
  }
  return n == 0 ? Eigen::Vector3d::Constant(kNaN) : Eigen::Vector3d(s / static_cast<double>(n));
}

/// |mean of points|, or NaN for none (noise_model's range; a range of ~0 is raised to 1 mm).
double centroid_range(const Points& points) {
  const Eigen::Vector3d c = finite_centroid(points);
  return c.allFinite() ? std::max(1e-3, c.norm()) : kNaN;
}

SensorEvidence evidence(const SensorMotionResult& sensor, const Points& points) {
  SensorEvidence e;
  e.available = sensor.state == SensorState::kAvailable && !points.empty();
  if (e.available) {
    e.rotation_error_rad = sensor.weight_error_rad;
    e.range_m = centroid_range(points);
  }
  return e;
}

/// Registration of one sensor and its comparison with the gyro (steps 2 and 4).
SensorMotionResult register_sensor(const Points& previous, const Points& current, bool has_previous,
                                   const std::optional<Eigen::Quaterniond>& q_imu, const MotionFusionParams& params) {
  SensorMotionResult r;
  r.num_points = current.size();
  if (!has_previous) {
    r.state = SensorState::kNoPrevious;
    return r;
  }
  if (previous.empty() || current.empty()) {
    r.state = SensorState::kMissing;
    return r;
  }
  Eigen::Isometry3d guess = Eigen::Isometry3d::Identity();
  if (params.initial_guess == "imu" && q_imu) guess.linear() = q_imu->toRotationMatrix();
  r.registration = register_points(previous, current, guess, params);
  const RegistrationStatus st = r.registration->status;
  const bool converged = st == RegistrationStatus::kOk || (params.accept_degenerate && st == RegistrationStatus::kDegenerate);
  if (q_imu) {
    const Eigen::Matrix3d R_reg = r.registration->T_target_source.linear();
    const Eigen::Matrix3d R_imu = q_imu->toRotationMatrix();
    r.rotation_error_rad = rotation_error_rad(R_reg, R_imu);
    const Eigen::AngleAxisd aa(R_imu.transpose() * R_reg);
    r.rotation_error_vector_rad = aa.angle() * aa.axis();
  }
  r.state = !converged ? SensorState::kFailed : (q_imu ? SensorState::kAvailable : SensorState::kNoGyro);
  return r;
}

}  // namespace

namespace {

ObjectHistoryParams history_params(const MotionFusionParams& p) {
  validate(p);
  ObjectHistoryParams h;
  h.window_frames = p.history_window_frames;
  h.min_frames = p.history_min_frames;
  h.association_gate_m = p.history_gate_m;
  h.max_missed_frames = p.history_max_missed_frames;
  return h;
}

}  // namespace

FrameFusion::FrameFusion(MotionFusionParams params)
    : params_(std::move(params)), object_history_(history_params(params_)) {}

void FrameFusion::reset() {
  previous_stamp_s_.reset();
  previous_lidar_.clear();
  previous_depth_.clear();
  lidar_errors_.clear();
  depth_errors_.clear();
  object_history_.reset();
}

void FrameFusion::window_error(SensorMotionResult& sensor, std::deque<double>& history) const {
  if (sensor.state != SensorState::kAvailable) return;
  history.push_back(sensor.rotation_error_rad);
  while (history.size() > static_cast<std::size_t>(params_.error_window_frames)) history.pop_front();
  double sum = 0.0;
  for (double e : history) sum += e;
  sensor.weight_error_rad = sum / static_cast<double>(history.size());
}

void FrameFusion::object_noise_weights(const FusionFrame& frame, const std::vector<Points>& lidar_per_object,
                                       FrameFusionResult& out) {
  const std::size_t n = frame.objects.size();
  std::vector<ObjectObservation> observations(n);
  std::vector<double> lidar_range(n, kNaN);
  for (std::size_t i = 0; i < n; ++i) {
    // The depth camera's points of the object as screened (not downsampled): what its mean is taken over.
    const Points& depth = frame.objects[i].depth_m;
    const Eigen::Vector3d cD = finite_centroid(depth), cL = finite_centroid(lidar_per_object[i]);
    ObjectObservation& ob = observations[i];
    ob.centroid_m = cD.allFinite() ? cD : cL;
    ob.depth_sigma_m = depth_object_sigma_m(depth, params_);
    if (cD.allFinite() && cL.allFinite() && cD.norm() > 0.0) ob.delta_m = (cL - cD).dot(cD.normalized());
    if (cL.allFinite()) lidar_range[i] = std::max(1e-3, cL.norm());
  }
  // Followed with the gyro's rotation over the interval and no translation: at 0.1 m/s and 10 Hz the rig moves
  // 1 cm a frame, well inside the gate, whereas a registration that went wrong (rotation errors of 0.08 rad seen
  // on lab frames) would move the tracks by more than the gate. Without the gyro: as if the rig stood.
  Eigen::Isometry3d T_track = Eigen::Isometry3d::Identity();
  if (out.gyro && out.gyro->status == GyroStatus::kOk && frame.imu_extrinsics_known) {
    T_track.linear() = out.q_imu_in_frame.toRotationMatrix();
  }
  const std::vector<ObjectHistoryStats> stats = object_history_.update(observations, T_track);
  out.objects.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    ObjectWeightResult w;
    w.id = frame.objects[i].id;
    w.track = stats[i].track;
    w.history_frames = stats[i].frames;
    // A sensor takes part wherever it has points of the object: its object sigma needs no registration. With
    // object_noise_agreement the IMU agreements count where both registrations were compared with the gyro,
    // else neither (error 0).
    SensorEvidence l, d;
    l.available = std::isfinite(lidar_range[i]);
    d.available = std::isfinite(observations[i].depth_sigma_m);
    const bool both = out.lidar.state == SensorState::kAvailable && out.depth.state == SensorState::kAvailable;
    l.rotation_error_rad = both ? out.lidar.weight_error_rad : 0.0;
    d.rotation_error_rad = both ? out.depth.weight_error_rad : 0.0;
    if (l.available) {
      l.object_sigma_m = lidar_object_sigma_m(stats[i], lidar_range[i], lidar_per_object[i].size(),
                                              params_.history_min_frames, params_);
      w.lidar_sigma_m = l.object_sigma_m;
    }
    if (d.available) {
      d.object_sigma_m = observations[i].depth_sigma_m;
      w.depth_sigma_m = d.object_sigma_m;
    }
    w.weights = compute_fusion_weights(l, d, params_);
    out.objects.push_back(w);
  }
}

FrameFusionResult FrameFusion::process(const FusionFrame& frame) {
  FrameFusionResult out;

  // Interval to the previous frame.
  if (previous_stamp_s_) {
    if (!(frame.stamp_s > *previous_stamp_s_)) {
      out.time_reset = true;
      reset();
    } else if (frame.stamp_s - *previous_stamp_s_ > params_.max_interval_s) {
      out.gap = true;
      out.previous_stamp_s = *previous_stamp_s_;
    } else {
      out.has_previous = true;
      out.previous_stamp_s = *previous_stamp_s_;
    }
  }

  // Step 1: the points, depth downsampled per object.
  VoxelNearestParams vp;
  vp.leaf_size_m = params_.depth_voxel_m;
  std::vector<Points> lidar_per_object(frame.objects.size()), depth_per_object(frame.objects.size());
  Points lidar_all, depth_all;
  for (std::size_t i = 0; i < frame.objects.size(); ++i) {
    const FusionObject& o = frame.objects[i];
    out.num_non_finite_points += append_finite(o.lidar_m, lidar_per_object[i]);
    VoxelNearestResult d = voxel_nearest_downsample(o.depth_m, vp);
    out.num_non_finite_points += d.num_non_finite;
    depth_per_object[i] = std::move(d.points);
    lidar_all.insert(lidar_all.end(), lidar_per_object[i].begin(), lidar_per_object[i].end());
    depth_all.insert(depth_all.end(), depth_per_object[i].begin(), depth_per_object[i].end());
  }

  // Step 3: the gyro over the interval, in F.
  std::optional<Eigen::Quaterniond> q_imu;
  if (out.has_previous && !frame.gyro.empty()) {
    GyroIntegrationParams gyro_params = params_;
    if (const auto& b = frame.gyro_bias_rad_s) gyro_params.gyro_bias_rad_s = {b->x(), b->y(), b->z()};
    out.gyro = integrate_gyro(frame.gyro, out.previous_stamp_s, frame.stamp_s, gyro_params);
    if (out.gyro->status == GyroStatus::kOk && frame.imu_extrinsics_known) {
      q_imu = rotate_into_frame(frame.R_frame_imu, out.gyro->q_begin_end);
      out.q_imu_in_frame = *q_imu;
    }
  }

  // Steps 2 and 4: registration per sensor, compared with the gyro.
  out.lidar = register_sensor(previous_lidar_, lidar_all, out.has_previous, q_imu, params_);
  out.depth = register_sensor(previous_depth_, depth_all, out.has_previous, q_imu, params_);

  // Step 5: weights of the frame and of each object, from the sensors' (windowed) rotation errors.
  window_error(out.lidar, lidar_errors_);
  window_error(out.depth, depth_errors_);
  // The frame's weights (its motion, the sensors' frame weights): object_noise_model has no history for a whole
  // frame, so they come from the per-point noise models there, as noise_model's.
  FusionWeightsParams frame_params = params_;
  if (frame_params.mode == "object_noise_model") frame_params.mode = "noise_model";
  out.frame_weights = compute_fusion_weights(evidence(out.lidar, lidar_all), evidence(out.depth, depth_all), frame_params);
  out.lidar.weight = out.frame_weights.lidar;
  out.depth.weight = out.frame_weights.depth;
  if (params_.mode == "object_noise_model") {
    object_noise_weights(frame, lidar_per_object, out);
  } else {
    out.objects.reserve(frame.objects.size());
    for (std::size_t i = 0; i < frame.objects.size(); ++i) {
      ObjectWeightResult w;
      w.id = frame.objects[i].id;
      w.weights = compute_fusion_weights(evidence(out.lidar, lidar_per_object[i]),
                                         evidence(out.depth, depth_per_object[i]), params_);
      out.objects.push_back(w);
    }
  }
  // Step 7: each object's share of the fused cloud.
  for (std::size_t i = 0; i < frame.objects.size(); ++i) {
    const WeightedCloud c = fuse_clouds(lidar_per_object[i], depth_per_object[i], out.objects[i].weights);
    for (std::size_t k = 0; k < c.points.size(); ++k) {
      out.fused_cloud.push_back(
          {c.points[k], c.weights[k], static_cast<uint8_t>(k < c.num_lidar ? 0 : 1), out.objects[i].id});
    }
  }

  // Step 6: the frame's motion.
  const auto registered = [](const SensorMotionResult& s) {
    return (s.state == SensorState::kAvailable || s.state == SensorState::kNoGyro) && s.registration;
  };
  const bool reg_l = registered(out.lidar), reg_d = registered(out.depth);
  if (reg_l || reg_d) {
    double wl = reg_l && reg_d ? (out.frame_weights.fusion_case == FusionCase::kNone ? 0.5 : out.frame_weights.lidar)
                               : (reg_l ? 1.0 : 0.0);
    const Eigen::Isometry3d Tl = reg_l ? out.lidar.registration->T_target_source : Eigen::Isometry3d::Identity();
    const Eigen::Isometry3d Td = reg_d ? out.depth.registration->T_target_source : Eigen::Isometry3d::Identity();
    out.motion.translation() = wl * Tl.translation() + (1.0 - wl) * Td.translation();
    out.motion.linear() = q_imu ? q_imu->toRotationMatrix() : (wl >= 0.5 ? Tl.linear() : Td.linear());
    out.motion_state = MotionState::kRegistered;
  } else if (q_imu) {
    out.motion.linear() = q_imu->toRotationMatrix();
    out.motion_state = MotionState::kRotationOnly;
  }

  previous_stamp_s_ = frame.stamp_s;
  previous_lidar_ = std::move(lidar_all);
  previous_depth_ = std::move(depth_all);
  return out;
}

}  // namespace cornfusion::fusion
