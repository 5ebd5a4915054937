// cornfusion::fusion::MotionFusion (DESIGN §5 steps 8-11, paper eqs. 4-20): per screened frame, each sensor's
// object points registered against the previous frame's, the gyro integrated over the same interval, each
// sensor's rotation compared with the IMU's, and the confidence weights of the frame's objects and of the
// fused obstacle cloud (motion_fusion.hpp; docs/algorithms/fusion.md, "The MotionFusion stage").
//
// In:  input_topic (default /stalks/objects: corn_msgs/ObjectPointsArray, points in header.frame_id F),
//      imu_topic (default /fusion/sync/imu: FusionSync's IMU slice of the same reference stamp, a PointCloud2
//      table time_offset_s, wx, wy, wz [, ax, ay, az], frame = the IMU's), /tf_static (F <- IMU, base_frame <- F).
// Out: output_topic (default /fusion/motion, corn_msgs/MotionEstimate): header = the input's stamp, frame_id F;
//        sensors [lidar, depth] (status, T_prev_curr in F, rotation, rotation error vector, score, iterations,
//        points, frame weight), objects (the per-object weights, input order), imu_rotation_rad (base_frame),
//        base_link_motion (T_prev_curr of base_frame) and its status;
//      obstacles_topic (default /fusion/obstacles, sensor_msgs/PointCloud2 in base_frame, or F while the
//        extrinsics are unknown): x, y, z (float32), weight (float32; each object's points sum to 1),
//        sensor (uint8: 0 LiDAR, 1 depth), instance_id (uint32).
// Pairing: an input frame waits for the IMU slice of its stamp; it is processed when the slice arrives, or
//   without gyro (imu_missing) when a later frame arrives first or more than max_pending_frames wait. Up to
//   max_imu_slices slices newer than the last processed frame are kept (the slices' subscription runs ahead
//   of the frames' when the stage is slower than the frame rate; imu_slices_dropped beyond), and a frame after
//   a dropped one integrates every slice of its interval.
// Bad input (counters; the stage never stops, every frame goes out):
//   malformed_lidar_<code> / malformed_depth_<code>  a cloud that cannot be read: no points of it
//   non_finite_points          NaN/Inf points skipped
//   malformed_imu_<code>       an IMU table without time_offset_s / wx / wy / wz: no gyro for its frame
//   imu_missing, imu_gap       no slice for the frame / the samples do not span the interval (gyro status gap)
//   extrinsics_missing         no /tf_static path F <- IMU (no gyro comparison) or base_frame <- F
//   bad_transform              a /tf_static entry that is not a rigid transform (ignored)
//   time_reset, interval_gap   a stamp not after the previous frame's / more than max_interval_s after it
// Also: tf_static_transforms, imu_slices_in, frames_in, frames_out, registration_<sensor>_<status>, sensor_<sensor>_<state>, fusion_<case>;
//   fusion_mode object_noise_model: objects_lidar_sigma_from_history / objects_lidar_sigma_from_model (an object's
//   LiDAR sigma learnt from its disagreement with the depth camera over history_min_frames or more, or not yet).
// Gyro bias (gyro_bias_mode estimate_stationary, GyroBiasEstimator): a frame's interval is integrated with the
//   estimate from the samples before it; then its samples, in stamp order, go to the estimator, its interval
//   marked moving when the registration moved faster than zupt_max_registered_speed_mps. Counters set to the
//   estimator's state after every frame (values, not sums): gyro_bias_<x|y|z>_pos_urad_s / _neg_urad_s (the estimate: one of the two is 0),
//   gyro_bias_<x|y|z>_sigma_urad_s (its standard error), gyro_bias_estimated (0: still gyro_bias_rad_s),
//   gyro_bias_stationary (the newest window), gyro_bias_windows_<stationary|moving|used|gap|no_accel|too_few>,
//   gyro_bias_windows_marked_moving (moving by the registration alone: zupt_max_registered_speed_mps),
//   gyro_bias_stationary_periods, gyro_bias_non_finite_samples; summed: imu_slices_without_accel.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "corn_msgs/msg/MotionEstimate.h"
#include "corn_msgs/msg/ObjectPointsArray.h"
#include "cornfusion/common/message_error.hpp"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/common/transform.hpp"
#include "cornfusion/fusion/motion_fusion.hpp"
#include "cornfusion/projection/transform_tree.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/PointCloud2.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace cornfusion::fusion {

struct MotionFusionStageParams : MotionFusionParams, GyroBiasParams {
  std::string input_topic = "/stalks/objects";
  std::string imu_topic = "/fusion/sync/imu";
  std::string output_topic = "/fusion/motion";
  std::string obstacles_topic = "/fusion/obstacles";
  std::string base_frame = "base_link";
  int max_pending_frames = 3;
  int max_imu_slices = 50;
  double zupt_max_registered_speed_mps = 0.03;  ///< faster registered frames mark their interval moving; 0 = off

  template <typename B>
  static void describe(B& p) {
    using P = MotionFusionStageParams;
    common::describe_base<P, MotionFusionParams>(p);
    common::describe_base<P, GyroBiasParams>(p);
    p.field("input_topic", &P::input_topic, "screened object points (corn_msgs/ObjectPointsArray)");
    p.field("imu_topic", &P::imu_topic, "FusionSync's IMU slice per reference stamp (PointCloud2 table)");
    p.field("output_topic", &P::output_topic, "per-frame motion, sensor errors and weights (corn_msgs/MotionEstimate)");
    p.field("obstacles_topic", &P::obstacles_topic, "fused obstacle cloud with per-point weights (PointCloud2)");
    p.field("base_frame", &P::base_frame, "robot frame of the obstacle cloud and the odometry increment");
    p.field("max_pending_frames", &P::max_pending_frames, "frames waiting for their IMU slice before going without")
        .range(1, 100);
    p.field("max_imu_slices", &P::max_imu_slices,
            "IMU slices kept for frames not processed yet (the slices' subscription may run ahead of the frames')")
        .range(2, 10000);
    p.field("zupt_max_registered_speed_mps", &P::zupt_max_registered_speed_mps,
            "gyro bias: a frame whose registered translation is faster is no stand, whatever the IMU shows "
            "(0 = IMU only) [m/s]")
        .range(0.0, 100.0);
  }
};

namespace {

namespace sm = corn_msgs::msg::SensorMotion_Constants;
namespace me = corn_msgs::msg::MotionEstimate_Constants;
namespace ow = corn_msgs::msg::ObjectWeight_Constants;
using ArrayPtr = std::shared_ptr<const corn_msgs::msg::ObjectPointsArray>;
using CloudPtr = std::shared_ptr<const sensor_msgs::msg::PointCloud2>;

geometry_msgs::msg::Vector3 to_vector3(const Eigen::Vector3d& v) {
  geometry_msgs::msg::Vector3 m;
  m.x(v.x());
  m.y(v.y());
  m.z(v.z());
  return m;
}

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

uint8_t sensor_status(const SensorMotionResult& s) {
  if (s.state == SensorState::kNoPrevious || s.state == SensorState::kMissing || !s.registration) {
    return sm::STATUS_MISSING;
  }
  switch (s.registration->status) {
    case RegistrationStatus::kOk: return sm::STATUS_OK;
    case RegistrationStatus::kNotConverged: return sm::STATUS_NOT_CONVERGED;
    case RegistrationStatus::kTooFewPoints: return sm::STATUS_TOO_FEW_POINTS;
    case RegistrationStatus::kNoOverlap: return sm::STATUS_NO_OVERLAP;
    case RegistrationStatus::kDegenerate: return sm::STATUS_DEGENERATE;
  }
  return sm::STATUS_MISSING;
}

uint8_t case_constant(FusionCase c) {
  switch (c) {
    case FusionCase::kBoth: return ow::CASE_BOTH;
    case FusionCase::kBothZeroError: return ow::CASE_BOTH_ZERO_ERROR;
    case FusionCase::kLidarOnly: return ow::CASE_LIDAR_ONLY;
    case FusionCase::kDepthOnly: return ow::CASE_DEPTH_ONLY;
    case FusionCase::kNone: return ow::CASE_NONE;
  }
  return ow::CASE_NONE;
}

corn_msgs::msg::SensorMotion sensor_message(const char* name, const std::string& frame, const SensorMotionResult& s) {
  corn_msgs::msg::SensorMotion m;
  m.sensor(name);
  m.frame_id(frame);
  m.status(sensor_status(s));
  if (s.registration) {
    m.motion(common::to_transform_msg(s.registration->T_target_source));
    m.rotation_rad(to_vector3(rotation_vector(s.registration->T_target_source.linear())));
    m.score(s.registration->score);
    m.iterations(static_cast<uint32_t>(s.registration->iterations));
  } else {
    m.motion(common::to_transform_msg(Eigen::Isometry3d::Identity()));
  }
  m.rotation_error_rad(to_vector3(s.rotation_error_vector_rad));
  m.points(static_cast<uint32_t>(s.num_points));
  m.weight(s.weight);
  return m;
}

}  // namespace

class MotionFusion : public runtime::Component {
 public:
  using Params = MotionFusionStageParams;

  explicit MotionFusion(const runtime::ComponentContext& ctx)
      : Component(ctx), p_(params<Params>()), fusion_(p_) {
    if (p_.gyro_bias_mode == "estimate_stationary") {
      const auto& b = p_.gyro_bias_rad_s;
      bias_.emplace(p_, Eigen::Vector3d(b[0], b[1], b[2]));
    }
    out_ = publisher<corn_msgs::msg::MotionEstimate>(p_.output_topic, runtime::Qos::reliable());
    obstacles_out_ = publisher<sensor_msgs::msg::PointCloud2>(p_.obstacles_topic, runtime::Qos::reliable());
    subscribe<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched(),
                                        [this](std::shared_ptr<const tf2_msgs::msg::TFMessage> m) { on_tf(*m); });
    runtime::Qos imu_qos = runtime::Qos::reliable();
    imu_qos.depth = 20;
    subscribe<sensor_msgs::msg::PointCloud2>(p_.imu_topic, imu_qos, [this](CloudPtr m) { on_imu(std::move(m)); });
    subscribe<corn_msgs::msg::ObjectPointsArray>(p_.input_topic, runtime::Qos::reliable(),
                                                 [this](ArrayPtr m) { on_objects(std::move(m)); });
  }

 private:
  void on_tf(const tf2_msgs::msg::TFMessage& m) {
    for (const auto& t : m.transforms()) {
      const auto T = common::to_isometry(t.transform());
      if (!T || t.header().frame_id().empty() || t.child_frame_id().empty() ||
          t.header().frame_id() == t.child_frame_id()) {
        count("bad_transform");
        logger().warn("/tf_static '" + t.header().frame_id() + "' -> '" + t.child_frame_id() + "': not a rigid transform");
        continue;
      }
      tree_.set(t.header().frame_id(), t.child_frame_id(), *T);
      count("tf_static_transforms");
    }
  }

  void on_imu(CloudPtr m) {
    count("imu_slices_in");
    const int64_t stamp = common::to_nanoseconds(m->header().stamp());
    slices_[stamp] = std::move(m);
    if (pending_.count(stamp)) {
      drain(stamp);
    }
    trim_slices();
  }

  void on_objects(ArrayPtr m) {
    count("frames_in");
    const int64_t stamp = common::to_nanoseconds(m->header().stamp());
    pending_[stamp] = std::move(m);
    if (slices_.count(stamp)) {
      drain(stamp);
    } else if (pending_.size() > static_cast<std::size_t>(p_.max_pending_frames)) {
      drain(pending_.begin()->first);
    }
  }

  /// Processes every pending frame up to and including `stamp`, in stamp order.
  void drain(int64_t stamp) {
    while (!pending_.empty() && pending_.begin()->first <= stamp) {
      const ArrayPtr frame = pending_.begin()->second;
      pending_.erase(pending_.begin());
      process(*frame);
    }
  }

  void trim_slices() {
    while (slices_.size() > static_cast<std::size_t>(p_.max_imu_slices)) {
      slices_.erase(slices_.begin());
      count("imu_slices_dropped");
    }
  }

  /// Gyro samples (absolute stamps) of the slices in (previous, stamp]; counts an unreadable slice. `readings`:
  /// the same samples with the accelerometer where the slice has ax, ay, az (for the bias estimator).
  std::vector<GyroSample> gyro_samples(int64_t previous_ns, int64_t stamp_ns, bool& have_slice, std::string& imu_frame,
                                       std::vector<ImuReading>& readings) {
    std::vector<GyroSample> out;
    have_slice = false;
    for (auto it = slices_.upper_bound(previous_ns); it != slices_.end() && it->first <= stamp_ns; ++it) {
      if (it->first == stamp_ns) have_slice = true;
      try {
        const common::PointCloud2View v(*it->second);
        const auto &t = v.field("time_offset_s"), &wx = v.field("wx"), &wy = v.field("wy"), &wz = v.field("wz");
        const common::FieldView *ax = v.find("ax"), *ay = v.find("ay"), *az = v.find("az");
        const bool with_accel = ax && ay && az;
        if (!with_accel && bias_ && v.size() > 0) count("imu_slices_without_accel");
        std::vector<ImuReading> slice_readings;
        for (std::size_t i = 0; i < v.size(); ++i) {
          GyroSample g;
          g.stamp_s = 1e-9 * static_cast<double>(it->first) + v.value(t, i);
          g.angular_velocity_rad_s = Eigen::Vector3d(v.value(wx, i), v.value(wy, i), v.value(wz, i));
          out.push_back(g);
          ImuReading r;
          r.stamp_s = g.stamp_s;
          r.angular_velocity_rad_s = g.angular_velocity_rad_s;
          r.has_accel = with_accel;
          if (with_accel) r.specific_force_mps2 = Eigen::Vector3d(v.value(*ax, i), v.value(*ay, i), v.value(*az, i));
          slice_readings.push_back(r);
        }
        readings.insert(readings.end(), slice_readings.begin(), slice_readings.end());
        if (!it->second->header().frame_id().empty()) imu_frame = it->second->header().frame_id();
      } catch (const common::MessageError& e) {
        count(std::string("malformed_imu_") + common::to_string(e.code()));
        logger().warn(std::string("IMU slice: ") + e.what());
      }
    }
    return out;
  }

  std::vector<Eigen::Vector3d> read(const sensor_msgs::msg::PointCloud2& cloud, const std::string& frame,
                                    const char* sensor) {
    common::XyzPoints xyz;
    try {
      xyz = common::read_xyz(cloud);
    } catch (const common::MessageError& e) {
      count(std::string("malformed_") + sensor + "_" + common::to_string(e.code()));
      logger().warn(std::string(sensor) + " points: " + e.what());
      return {};
    }
    if (xyz.dropped_non_finite > 0) count("non_finite_points", xyz.dropped_non_finite);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (!cloud.header().frame_id().empty() && cloud.header().frame_id() != frame) {
      const auto Tc = tree_.lookup(frame, cloud.header().frame_id());
      if (!Tc) {
        missing_extrinsics(frame, cloud.header().frame_id());
        return {};
      }
      T = *Tc;
    }
    std::vector<Eigen::Vector3d> out;
    out.reserve(xyz.points.size());
    for (const Eigen::Vector3f& p : xyz.points) out.push_back(T * p.cast<double>());
    return out;
  }

  void process(const corn_msgs::msg::ObjectPointsArray& in) {
    const std::string& frame = in.header().frame_id();
    const int64_t stamp_ns = common::to_nanoseconds(in.header().stamp());
    FusionFrame f;
    f.stamp_s = 1e-9 * static_cast<double>(stamp_ns);
    for (const auto& o : in.objects()) {
      FusionObject fo;
      fo.id = o.instance_id();
      fo.lidar_m = read(o.lidar_points(), frame, "lidar");
      fo.depth_m = read(o.depth_points(), frame, "depth");
      f.objects.push_back(std::move(fo));
    }
    bool have_slice = false;
    std::string imu_frame;
    const int64_t previous_ns = previous_ns_.value_or(stamp_ns);
    std::vector<ImuReading> readings;
    if (previous_ns_ && *previous_ns_ < stamp_ns) {
      f.gyro = gyro_samples(previous_ns, stamp_ns, have_slice, imu_frame, readings);
    }
    // The gyro bias: the estimate from the samples before this interval.
    if (bias_) {
      if (previous_ns_ && *previous_ns_ >= stamp_ns) bias_->restart_stream();  // time went back
      f.gyro_bias_rad_s = bias_->bias_rad_s();
    }
    if (previous_ns_ && *previous_ns_ < stamp_ns && !have_slice) {
      count("imu_missing");
      logger().warn("no IMU slice for the frame at " + std::to_string(stamp_ns) + " ns: no gyro comparison");
    }
    if (!imu_frame.empty()) {
      if (const auto T = tree_.lookup(frame, imu_frame)) {
        f.imu_extrinsics_known = true;
        f.R_frame_imu = T->linear();
      } else {
        missing_extrinsics(frame, imu_frame);
      }
    }
    const FrameFusionResult r = fusion_.process(f);
    if (bias_) {
      // The registration saw the rig move: the interval is no stand (the IMU cannot tell constant velocity).
      const double dt_s = r.has_previous ? f.stamp_s - r.previous_stamp_s : 0.0;
      if (p_.zupt_max_registered_speed_mps > 0.0 && r.motion_state == MotionState::kRegistered && dt_s > 0.0 &&
          r.motion.translation().norm() > p_.zupt_max_registered_speed_mps * dt_s) {
        bias_->mark_moving(r.previous_stamp_s, f.stamp_s);
      }
      // A slice's table is ascending; consecutive slices share their bracketing sample (skipped as repeated).
      // Non-finite stamps cannot be ordered: they go to the estimator first, which counts and skips them.
      std::stable_partition(readings.begin(), readings.end(), [](const ImuReading& a) { return !std::isfinite(a.stamp_s); });
      const auto finite_begin = std::find_if(readings.begin(), readings.end(),
                                             [](const ImuReading& a) { return std::isfinite(a.stamp_s); });
      std::stable_sort(finite_begin, readings.end(),
                       [](const ImuReading& a, const ImuReading& b) { return a.stamp_s < b.stamp_s; });
      bias_->add(readings);
      publish_bias_state();
    }
    previous_ns_ = stamp_ns;
    // Slices up to this frame are used.
    slices_.erase(slices_.begin(), slices_.upper_bound(stamp_ns));
    publish(in, r);
  }

  void publish(const corn_msgs::msg::ObjectPointsArray& in, const FrameFusionResult& r) {
    const std::string& frame = in.header().frame_id();
    if (r.time_reset) count("time_reset");
    if (r.gap) count("interval_gap");
    if (r.gyro && r.gyro->status == GyroStatus::kGap) count("imu_gap");
    if (r.num_non_finite_points > 0) count("non_finite_points", r.num_non_finite_points);
    for (const auto& [name, s] : {std::pair<const char*, const SensorMotionResult*>{"lidar", &r.lidar}, {"depth", &r.depth}}) {
      count(std::string("sensor_") + name + "_" + to_string(s->state));
      if (s->registration) count(std::string("registration_") + name + "_" + to_string(s->registration->status));
    }
    count(std::string("fusion_") + to_string(r.frame_weights.fusion_case));

    corn_msgs::msg::MotionEstimate m;
    m.header(in.header());
    if (r.has_previous || r.gap) m.previous_stamp(common::from_nanoseconds(static_cast<int64_t>(std::llround(r.previous_stamp_s * 1e9))));
    m.imu_samples(r.gyro ? static_cast<uint32_t>(r.gyro->num_samples_used) : 0u);
    m.sensors().push_back(sensor_message("lidar", frame, r.lidar));
    m.sensors().push_back(sensor_message("depth", frame, r.depth));
    m.fusion_mode(p_.mode);
    for (const auto& o : r.objects) {
      if (p_.mode == "object_noise_model" && std::isfinite(o.lidar_sigma_m)) {
        count(o.history_frames >= static_cast<std::size_t>(p_.history_min_frames) ? "objects_lidar_sigma_from_history"
                                                                                 : "objects_lidar_sigma_from_model");
      }
      corn_msgs::msg::ObjectWeight w;
      w.instance_id(o.id);
      w.lidar_weight(o.weights.lidar);
      w.depth_weight(o.weights.depth);
      w.fusion_case(case_constant(o.weights.fusion_case));
      m.objects().push_back(w);
    }
    const auto T_base_frame = tree_.lookup(p_.base_frame, frame);
    if (!T_base_frame) missing_extrinsics(p_.base_frame, frame);
    const Eigen::Isometry3d T_bf = T_base_frame.value_or(Eigen::Isometry3d::Identity());
    // The motion of F expressed for base_frame (rigid rig): T_b = T_bf T_f T_bf^-1.
    const Eigen::Isometry3d T_base_motion = T_bf * r.motion * T_bf.inverse();
    m.imu_rotation_rad(to_vector3(T_bf.linear() * rotation_vector(r.q_imu_in_frame.toRotationMatrix())));
    // Without base_frame <- F the increment cannot be expressed for base_link: identity, BASE_MISSING.
    const MotionState state = T_base_frame ? r.motion_state : MotionState::kMissing;
    m.base_link_motion(common::to_transform_msg(state == MotionState::kMissing ? Eigen::Isometry3d::Identity() : T_base_motion));
    m.base_link_motion_status(state == MotionState::kRegistered     ? me::BASE_OK
                              : state == MotionState::kRotationOnly ? me::BASE_ROTATION_ONLY
                                                                    : me::BASE_MISSING);
    out_.publish(std::move(m));
    obstacles_out_.publish(obstacle_cloud(in, r, T_base_frame));
    count("frames_out");
  }

  sensor_msgs::msg::PointCloud2 obstacle_cloud(const corn_msgs::msg::ObjectPointsArray& in, const FrameFusionResult& r,
                                               const std::optional<Eigen::Isometry3d>& T_base_frame) const {
    namespace pf = sensor_msgs::msg::PointField_Constants;
    std_msgs::msg::Header h = in.header();
    if (T_base_frame) h.frame_id(p_.base_frame);
    auto cloud = common::make_point_cloud2(h,
                                           {{"x", pf::FLOAT32},
                                            {"y", pf::FLOAT32},
                                            {"z", pf::FLOAT32},
                                            {"weight", pf::FLOAT32},
                                            {"sensor", pf::UINT8},
                                            {"instance_id", pf::UINT32}},
                                           r.fused_cloud.size());
    if (r.fused_cloud.empty()) return cloud;
    common::PointCloud2Writer w(cloud);
    const auto &fw = w.field("weight"), &fs = w.field("sensor"), &fi = w.field("instance_id");
    const Eigen::Isometry3d T = T_base_frame.value_or(Eigen::Isometry3d::Identity());
    for (std::size_t i = 0; i < r.fused_cloud.size(); ++i) {
      const FusedPoint& p = r.fused_cloud[i];
      w.set_xyz(i, (T * p.point_m).cast<float>());
      w.set(fw, i, p.weight);
      w.set(fs, i, p.sensor);
      w.set(fi, i, p.object_id);
    }
    return cloud;
  }

  /// Sets the counter `name` to `value` (counters add modulo 2^64, so adding the difference sets it).
  void set_value(const std::string& name, uint64_t value) {
    uint64_t& last = values_[name];
    count(name, value - last);
    last = value;
  }

  void publish_bias_state() {
    const GyroBiasState& s = bias_->state();
    const auto urad = [](double v) { return static_cast<uint64_t>(std::llround(std::min(std::abs(v), 1e3) * 1e6)); };
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      const double b = s.bias_rad_s[i];
      set_value(std::string("gyro_bias_") + axes[i] + "_pos_urad_s", b > 0.0 ? urad(b) : 0);
      set_value(std::string("gyro_bias_") + axes[i] + "_neg_urad_s", b < 0.0 ? urad(b) : 0);
      set_value(std::string("gyro_bias_") + axes[i] + "_sigma_urad_s", urad(s.standard_error_rad_s[i]));
    }
    set_value("gyro_bias_estimated", s.estimated ? 1 : 0);
    set_value("gyro_bias_stationary", s.stationary ? 1 : 0);
    set_value("gyro_bias_windows_stationary", s.windows_stationary);
    set_value("gyro_bias_windows_moving", s.windows_moving);
    set_value("gyro_bias_windows_used", s.windows_used);
    set_value("gyro_bias_windows_gap", s.windows_gap);
    set_value("gyro_bias_windows_no_accel", s.windows_no_accel);
    set_value("gyro_bias_windows_too_few", s.windows_too_few);
    set_value("gyro_bias_windows_marked_moving", s.windows_marked_moving);
    set_value("gyro_bias_stationary_periods", s.stationary_periods);
    set_value("gyro_bias_non_finite_samples", s.num_non_finite);
    set_value("gyro_bias_repeated_samples", s.num_repeated);
    set_value("gyro_bias_windows_gyro_only", s.windows_gyro_only);
    // At the end of a stationary period that updated the estimate: the estimate, once.
    if (!s.stationary && s.windows_used != logged_windows_) {
      logged_windows_ = s.windows_used;
      char line[256];
      std::snprintf(line, sizeof line,
                    "gyro bias estimate after %zu stationary windows in %zu periods: [%.1f, %.1f, %.1f] urad/s, "
                    "standard error [%.1f, %.1f, %.1f]",
                    s.windows_used, s.stationary_periods, 1e6 * s.bias_rad_s.x(), 1e6 * s.bias_rad_s.y(),
                    1e6 * s.bias_rad_s.z(), 1e6 * s.standard_error_rad_s.x(), 1e6 * s.standard_error_rad_s.y(),
                    1e6 * s.standard_error_rad_s.z());
      logger().info(line);
    }
  }

  void missing_extrinsics(const std::string& target, const std::string& source) {
    count("extrinsics_missing");
    if (warned_.insert(target + "<-" + source).second) {
      logger().warn("no /tf_static path from '" + source + "' to '" + target + "' (yet)");
    }
  }

  Params p_;
  FrameFusion fusion_;
  std::optional<GyroBiasEstimator> bias_;  ///< gyro_bias_mode estimate_stationary
  std::map<std::string, uint64_t> values_;  ///< set_value()'s counters as last set
  std::size_t logged_windows_ = 0;
  projection::TransformTree tree_;
  std::map<int64_t, CloudPtr> slices_;
  std::map<int64_t, ArrayPtr> pending_;
  std::optional<int64_t> previous_ns_;
  std::set<std::string> warned_;
  runtime::Publisher<corn_msgs::msg::MotionEstimate> out_;
  runtime::Publisher<sensor_msgs::msg::PointCloud2> obstacles_out_;
};

}  // namespace cornfusion::fusion

CORNFUSION_REGISTER_COMPONENT(cornfusion::fusion::MotionFusion)
