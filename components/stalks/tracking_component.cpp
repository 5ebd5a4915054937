// cornfusion::stalks::StalkTracking (issue 7 items 2-3, paper 3.4): the stalks of each frame (StalkClustering's
// StalkArray) associated over time in an odometry frame with StalkTracker (tracking.hpp), so each plant's stalk
// keeps one track id while the robot drives past it, and the row lines (row_fit.hpp) fitted to the tracked
// stalks beside the robot (docs/algorithms/stalks.md, "The StalkTracking component").
//
// In:  input_topic (default /stalks/clusters, corn_msgs/StalkArray; centres in header.frame_id),
//      /tf_static (the points' frame -> base_frame),
//      the odometry, by `odometry`:
//        motion_estimate: motion_topic (default /fusion/motion, corn_msgs/MotionEstimate): base_link_motion =
//          T_prev_curr of base_link from previous_stamp to header.stamp; chained into T_odom_base per stamp,
//          odom = base_link at the first stamp of the chain (z up if the robot stood level there);
//        ground_truth: truth_topic (default /ground_truth/frame, corn_msgs/GroundTruth): robot_pose (base_link
//          in the field frame) as T_odom_base — the simulator's truth, for evaluating tracking without
//          odometry error;
//        none: T_odom_base = identity (a standing robot: the turntable).
// A stalk frame waits for the pose of its stamp; once max_pending_frames newer stalk frames wait, the oldest
// is tracked with the newest pose known (status ODOMETRY_MISSING, counted odometry_missing).
// The tracker corrects the odometry's drift against its map of confirmed stalks (tracking.hpp: C); everything
// published is in the corrected odom (base_pose = C · T_odom_base).
// Out: tracks_topic (default /stalks/tracks, corn_msgs/StalkTracks): per stalk frame, every track seen within
//      the last max_age_frames frames (by id), refined position in base_frame and odom, the frame's stalk id
//      and fragments where it was seen now; rows_topic (default /stalks/rows, corn_msgs/RowLines): fit_rows()
//      over the confirmed tracks of that list whose position in base_frame has row_min_x_m <= x <= row_max_x_m.
// Diagnostics: tf_static_transforms, frames_in, frames_out, stalks_in, tracks_new, tracks_forgotten, odometry_missing,
//   odometry_rotation_only, odometry_gaps (a MotionEstimate whose previous_stamp has no pose: chained from the
//   newest pose), motion_out_of_order, extrinsics_missing (the frame is not tracked, an empty StalkTracks goes
//   out), bad_transform, non_finite_stalks, rows_valid, tracks_reassociated (observations taken by the second
//   gate), drift_corrections (frames whose drift correction step was applied).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "corn_msgs/msg/GroundTruth.h"
#include "corn_msgs/msg/MotionEstimate.h"
#include "corn_msgs/msg/RowLines.h"
#include "corn_msgs/msg/StalkArray.h"
#include "corn_msgs/msg/StalkTracks.h"
#include "cornfusion/common/base_binder.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/common/transform.hpp"
#include "cornfusion/projection/transform_tree.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "cornfusion/stalks/error.hpp"
#include "cornfusion/stalks/row_fit.hpp"
#include "cornfusion/stalks/tracking.hpp"
#include "tf2_msgs/msg/TFMessage.h"

namespace cornfusion::stalks {

/// StalkTracking's parameters: the tracker's (StalkTrackerParams) and the row fit's (RowFitParams), same names and
/// constraints, plus the wiring.
struct StalkTrackingParams : StalkTrackerParams, RowFitParams {
  StalkTrackingParams() { forget_after_frames = 600; }  // 60 s at 10 Hz: a long run's map stays bounded

  std::string input_topic = "/stalks/clusters";
  std::string tracks_topic = "/stalks/tracks";
  std::string rows_topic = "/stalks/rows";
  /// Where T_odom_base comes from: "motion_estimate", "ground_truth" or "none".
  std::string odometry = "motion_estimate";
  std::string motion_topic = "/fusion/motion";
  std::string truth_topic = "/ground_truth/frame";
  std::string base_frame = "base_link";
  std::string odom_frame = "odom";
  int max_pending_frames = 10;
  int max_age_frames = 50;
  double row_min_x_m = -1.0;
  double row_max_x_m = 3.0;


  template <typename B>
  static void describe(B& p) {
    using P = StalkTrackingParams;
    common::describe_base<P, StalkTrackerParams>(p);
    common::describe_base<P, RowFitParams>(p);
    p.field("input_topic", &P::input_topic, "StalkArray in (StalkClustering's stalks_topic)");
    p.field("tracks_topic", &P::tracks_topic, "StalkTracks out: stable track ids per frame");
    p.field("rows_topic", &P::rows_topic, "RowLines out: a line per side, lateral offset, heading, quality");
    p.field("odometry", &P::odometry,
            "T_odom_base from: motion_estimate (motion_topic), ground_truth (truth_topic robot_pose), none (standing)")
        .choices({"motion_estimate", "ground_truth", "none"});
    p.field("motion_topic", &P::motion_topic, "MotionEstimate in (odometry: motion_estimate)");
    p.field("truth_topic", &P::truth_topic, "GroundTruth in (odometry: ground_truth)");
    p.field("base_frame", &P::base_frame, "robot frame of the published positions and row lines");
    p.field("odom_frame", &P::odom_frame, "name of the odometry frame in StalkTracks");
    p.field("max_pending_frames", &P::max_pending_frames,
            "stalk frames waiting for their pose before the oldest is tracked with the newest pose").range(1, 1000);
    p.field("max_age_frames", &P::max_age_frames, "publish the tracks seen within this many frames").range(1, 100000);
    p.field("row_min_x_m", &P::row_min_x_m, "row fit: tracks with base_frame x below this are left out [m]");
    p.field("row_max_x_m", &P::row_max_x_m, "row fit: tracks with base_frame x above this are left out [m]");
    p.check("row_max_x_m", [](const P& v) {
      return v.row_max_x_m > v.row_min_x_m ? std::string() : std::string("must be > row_min_x_m");
    });
  }

  StalkTrackerParams tracker() const { return *this; }
  RowFitParams rows() const { return *this; }
};

namespace {

namespace tc = corn_msgs::msg::StalkTracks_Constants;
namespace mc = corn_msgs::msg::MotionEstimate_Constants;

std::optional<Eigen::Isometry3d> isometry(const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
  const double n = q.norm();
  if (!std::isfinite(n) || n < 1e-9 || !p.allFinite() || !q.coeffs().allFinite()) return std::nullopt;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = p;
  return T;
}

std::optional<Eigen::Isometry3d> to_isometry(const geometry_msgs::msg::Pose& p) {
  return isometry(Eigen::Quaterniond(p.orientation().w(), p.orientation().x(), p.orientation().y(), p.orientation().z()),
                  Eigen::Vector3d(p.position().x(), p.position().y(), p.position().z()));
}

geometry_msgs::msg::Point to_point(const Eigen::Vector3d& v) {
  geometry_msgs::msg::Point p;
  p.x(v.x());
  p.y(v.y());
  p.z(v.z());
  return p;
}

corn_msgs::msg::RowLine to_msg(const RowLine& l) {
  corn_msgs::msg::RowLine m;
  m.valid(l.valid);
  m.point(to_point(Eigen::Vector3d(l.point_m.x(), l.point_m.y(), 0.0)));
  m.direction().x(l.direction.x());
  m.direction().y(l.direction.y());
  m.direction().z(0.0);
  m.offset_m(l.offset_m);
  m.rms_m(l.rms_m);
  m.num_stalks(static_cast<uint32_t>(l.num_stalks));
  m.num_outliers(static_cast<uint32_t>(l.num_outliers));
  return m;
}

/// A pose of base_link in odom, and how it was obtained.
struct OdomPose {
  Eigen::Isometry3d T_odom_base = Eigen::Isometry3d::Identity();
  uint8_t status = tc::ODOMETRY_OK;
};

}  // namespace

class StalkTracking : public runtime::Component {
 public:
  using Params = StalkTrackingParams;

  explicit StalkTracking(const runtime::ComponentContext& ctx)
      : Component(ctx), p_(params<Params>()), tracker_(p_.tracker()) {
    validate(p_.rows());
    tracks_pub_ = publisher<corn_msgs::msg::StalkTracks>(p_.tracks_topic, runtime::Qos::reliable());
    rows_pub_ = publisher<corn_msgs::msg::RowLines>(p_.rows_topic, runtime::Qos::reliable());
    subscribe<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched(),
                                        [this](std::shared_ptr<const tf2_msgs::msg::TFMessage> m) { on_tf(*m); });
    runtime::Qos q = runtime::Qos::reliable();
    q.depth = 100;
    subscribe<corn_msgs::msg::StalkArray>(p_.input_topic, q, [this](std::shared_ptr<const corn_msgs::msg::StalkArray> m) {
      count("frames_in");
      pending_[common::to_nanoseconds(m->header().stamp())] = std::move(m);
      process();
    });
    if (p_.odometry == "motion_estimate") {
      subscribe<corn_msgs::msg::MotionEstimate>(p_.motion_topic, q,
                                                [this](std::shared_ptr<const corn_msgs::msg::MotionEstimate> m) {
                                                  on_motion(*m);
                                                  process();
                                                });
    } else if (p_.odometry == "ground_truth") {
      subscribe<corn_msgs::msg::GroundTruth>(p_.truth_topic, q, [this](std::shared_ptr<const corn_msgs::msg::GroundTruth> m) {
        on_truth(*m);
        process();
      });
    }
  }

 private:
  void on_tf(const tf2_msgs::msg::TFMessage& m) {
    for (const auto& t : m.transforms()) {
      const auto T = common::to_isometry(t.transform());
      try {
        if (!T) throw std::invalid_argument("not a rigid transform");
        tree_.set(t.header().frame_id(), t.child_frame_id(), *T);
        count("tf_static_transforms");
      } catch (const std::invalid_argument& e) {
        fail("bad_transform", "/tf_static '" + t.header().frame_id() + "' -> '" + t.child_frame_id() + "': " + e.what());
      }
    }
  }

  /// Chains base_link_motion: pose(stamp) = pose(previous_stamp) * T_prev_curr.
  void on_motion(const corn_msgs::msg::MotionEstimate& m) {
    const int64_t t = common::to_nanoseconds(m.header().stamp());
    const int64_t prev = common::to_nanoseconds(m.previous_stamp());
    if (!poses_.empty() && t <= poses_.rbegin()->first) {
      fail("motion_out_of_order", "MotionEstimate at " + std::to_string(t) + " ns is not newer than the last one");
      return;
    }
    OdomPose pose;
    std::optional<Eigen::Isometry3d> inc = common::to_isometry(m.base_link_motion());
    const uint8_t status = m.base_link_motion_status();
    if (status == mc::BASE_MISSING || !inc) {
      if (!inc) fail("bad_motion", "MotionEstimate at " + std::to_string(t) + " ns: base_link_motion is not rigid");
      count("odometry_missing");
      inc = Eigen::Isometry3d::Identity();
      pose.status = tc::ODOMETRY_MISSING;
    } else if (status == mc::BASE_ROTATION_ONLY) {
      count("odometry_rotation_only");
      pose.status = tc::ODOMETRY_ROTATION_ONLY;
    }
    Eigen::Isometry3d T_odom_prev = Eigen::Isometry3d::Identity();  // the chain's first stamp defines odom
    if (const auto it = poses_.find(prev); it != poses_.end()) {
      T_odom_prev = it->second.T_odom_base;
    } else if (!poses_.empty()) {
      count("odometry_gaps");
      T_odom_prev = poses_.rbegin()->second.T_odom_base;
    } else {
      poses_[prev] = OdomPose{};
    }
    pose.T_odom_base = T_odom_prev * *inc;
    poses_[t] = pose;
    trim_poses();
  }

  void on_truth(const corn_msgs::msg::GroundTruth& m) {
    const auto T = to_isometry(m.robot_pose());
    if (!T) {
      fail("bad_truth_pose", "GroundTruth robot_pose is not a rigid transform");
      return;
    }
    poses_[common::to_nanoseconds(m.header().stamp())] = OdomPose{*T, tc::ODOMETRY_OK};
    trim_poses();
  }

  void trim_poses() {
    while (poses_.size() > 1000) poses_.erase(poses_.begin());
  }

  /// Tracks the waiting stalk frames in stamp order, as far as their poses are known.
  void process() {
    while (!pending_.empty()) {
      const auto it = pending_.begin();
      std::optional<OdomPose> pose;
      if (p_.odometry == "none") {
        pose = OdomPose{Eigen::Isometry3d::Identity(), tc::ODOMETRY_NONE};
      } else if (const auto pz = poses_.find(it->first); pz != poses_.end()) {
        pose = pz->second;
      } else if (pending_.size() > static_cast<std::size_t>(p_.max_pending_frames)) {
        count("odometry_missing");
        logger().warn("no pose for the stalk frame at " + std::to_string(it->first) + " ns: the newest pose is held");
        pose = OdomPose{last_pose_.T_odom_base, tc::ODOMETRY_MISSING};
      }
      if (!pose) return;
      track(*it->second, *pose);
      pending_.erase(it);
    }
  }

  void track(const corn_msgs::msg::StalkArray& in, const OdomPose& pose) {
    last_pose_ = pose;
    corn_msgs::msg::StalkTracks out;
    out.header(in.header());
    out.header().frame_id(p_.base_frame);
    out.odom_frame(p_.odom_frame);
    Eigen::Isometry3d C = Eigen::Isometry3d::Identity();
    C.matrix() = tracker_.correction();
    set_base_pose(out, C * pose.T_odom_base);  // replaced once this frame's correction is known
    out.odometry_status(pose.status);
    corn_msgs::msg::RowLines rows;
    rows.header(out.header());

    const auto T_base_points = tree_.lookup(p_.base_frame, in.header().frame_id());
    if (!T_base_points) {
      fail("extrinsics_missing", "no /tf_static path from '" + in.header().frame_id() + "' to '" + p_.base_frame +
                                     "': the frame's stalks are not tracked");
    } else {
      const Eigen::Isometry3d T_odom_points = pose.T_odom_base * *T_base_points;
      std::vector<StalkObservation> obs;
      std::vector<const corn_msgs::msg::Stalk*> source;
      for (const auto& s : in.stalks()) {
        StalkObservation o;
        o.centre_m = T_odom_points * Eigen::Vector3d(s.centre().x(), s.centre().y(), s.centre().z());
        o.diameter_m = s.diameter_m();
        o.num_points = s.num_points();
        if (!o.centre_m.allFinite()) {
          count("non_finite_stalks");
          continue;
        }
        obs.push_back(o);
        source.push_back(&s);
      }
      count("stalks_in", obs.size());
      const TrackerUpdate u = tracker_.update(obs);
      count("tracks_new", u.num_new_tracks);
      if (u.num_forgotten > 0) count("tracks_forgotten", u.num_forgotten);
      if (u.num_reassociated > 0) count("tracks_reassociated", u.num_reassociated);
      if (u.drift_corrected) count("drift_corrections");
      // The tracks live in the drift-corrected odom: base_link's pose there is C · T_odom_base.
      C.matrix() = tracker_.correction();
      const Eigen::Isometry3d T_odom_base = C * pose.T_odom_base;
      set_base_pose(out, T_odom_base);
      std::map<std::uint64_t, const corn_msgs::msg::Stalk*> seen;
      for (std::size_t k = 0; k < obs.size(); ++k) seen[u.id_of_observation[k]] = source[k];

      const Eigen::Isometry3d T_base_odom = T_odom_base.inverse();
      const std::int64_t now = tracker_.frames() - 1;
      std::vector<Eigen::Vector3d> row_stalks;
      for (const TrackedStalk& tr : tracker_.tracks()) {
        if (now - tr.last_frame >= p_.max_age_frames) continue;
        corn_msgs::msg::StalkTrack m;
        m.track_id(static_cast<uint32_t>(tr.id));
        if (const auto s = seen.find(tr.id); s != seen.end()) {
          m.stalk_id(s->second->id());
          m.fragment_ids(s->second->fragment_ids());
        }
        const Eigen::Vector3d p_base = T_base_odom * tr.position_m;
        m.position(to_point(p_base));
        m.position_odom(to_point(tr.position_m));
        m.diameter_m(tr.diameter_m);
        m.observations(static_cast<uint32_t>(tr.observations));
        m.frames_since_seen(static_cast<uint32_t>(now - tr.last_frame));
        m.confirmed(tr.confirmed);
        out.tracks().push_back(std::move(m));
        if (tr.confirmed && p_base.x() >= p_.row_min_x_m && p_base.x() <= p_.row_max_x_m) row_stalks.push_back(p_base);
      }
      const RowFit fit = fit_rows(row_stalks, p_.rows());
      rows.left(to_msg(fit.left));
      rows.right(to_msg(fit.right));
      rows.valid(fit.valid);
      rows.lateral_offset_m(fit.lateral_offset_m);
      rows.heading_rad(fit.heading_rad);
      rows.heading_error_rad(-fit.heading_rad);
      rows.quality(fit.quality);
      rows.num_stalks(static_cast<uint32_t>(row_stalks.size()));
      if (fit.valid) count("rows_valid");
    }
    if (!rows.valid()) {
      rows.lateral_offset_m(std::nan(""));
      rows.heading_rad(std::nan(""));
      rows.heading_error_rad(std::nan(""));
    }
    tracks_pub_.publish(std::move(out));
    rows_pub_.publish(std::move(rows));
    count("frames_out");
  }

  static void set_base_pose(corn_msgs::msg::StalkTracks& out, const Eigen::Isometry3d& T) {
    const Eigen::Quaterniond q(T.linear());
    out.base_pose().position(to_point(T.translation()));
    out.base_pose().orientation().w(q.w());
    out.base_pose().orientation().x(q.x());
    out.base_pose().orientation().y(q.y());
    out.base_pose().orientation().z(q.z());
  }

  void fail(const std::string& counter, const std::string& why) {
    count(counter);
    logger().warn(why);
  }

  Params p_;
  StalkTracker tracker_;
  projection::TransformTree tree_;
  std::map<int64_t, std::shared_ptr<const corn_msgs::msg::StalkArray>> pending_;
  std::map<int64_t, OdomPose> poses_;
  OdomPose last_pose_;
  runtime::Publisher<corn_msgs::msg::StalkTracks> tracks_pub_;
  runtime::Publisher<corn_msgs::msg::RowLines> rows_pub_;
};

}  // namespace cornfusion::stalks

CORNFUSION_REGISTER_COMPONENT(cornfusion::stalks::StalkTracking)
