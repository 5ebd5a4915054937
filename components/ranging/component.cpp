// cornfusion::ranging::ObjectRanging (DESIGN §5 step 13, paper 3.2 / Tables 2-3): per leaf and stalk of a
// screened frame, its points moved into base_link with the extrinsics from /tf_static and ranged with
// range_object() (object_range.hpp): mean forward distance, centroid, range, lateral offset, alpha-shape hull
// and its extreme points (docs/algorithms/ranging.md, "The ObjectRanging component").
//
// In:  input_topic (default /fusion/object_points, ContourScreening's output: corn_msgs/ObjectPointsArray, points
//      in header.frame_id, the camera optical frame), /tf_static (tf2_msgs/TFMessage, latched).
// Out: output_topic (default /corn/features, corn_msgs/CornFeatures): header = the input's stamp, frame_id =
//      base_frame; leaves and stalks in input order.
// Which points (mode):
//   lidar: the LiDAR points; depth: the depth points;
//   fused: both, with the LiDAR weight w: mean distance and centroid = w * LiDAR's + (1 - w) * depth's, hull
//     and extremes from the union of the points. w = the object's confidence weight from weights_topic
//     (MotionFusion's corn_msgs/MotionEstimate of the same stamp, DESIGN §5 step 11), or the fixed
//     lidar_weight when weights_topic is empty, the estimate has no weight for the object (CASE_NONE: no
//     registration, e.g. the first frame) or does not come (FLAG_FIXED_WEIGHT, counted). A sensor with fewer
//     than min_points points is left out when the other has enough (w = 1 or 0, FLAG_LIDAR_ONLY /
//     FLAG_DEPTH_ONLY).
// Waiting for the weights (fused mode with weights_topic): a frame waits for the estimate of its stamp; when
// more than max_pending_frames frames wait, the oldest goes out with the fixed weight (weights_missing).
// Stable stalk ids (tracks_topic, any mode): a frame also waits for StalkTracking's corn_msgs/StalkTracks of its
// stamp and sets each stalk's track_id to the track whose stalk_id is the stalk's id (0: not tracked in this
// frame); a frame pushed out by max_pending_frames without its tracks goes out with track_id 0 (tracks_missing).
// Rules for bad input (counters; the stage never stops):
//   extrinsics_missing  no /tf_static path from the input frame to base_frame: the frame is not published
//                       (frames_dropped); from a cloud's own frame (when it differs): that sensor's points are
//                       not used
//   bad_transform       a /tf_static entry that is not a rigid transform (ignored)
//   malformed_lidar_<code> / malformed_depth_<code>   a cloud that cannot be read: that sensor has no points
//   lidar_non_finite / depth_non_finite               NaN / Inf points, dropped (one count per point)
//   objects_without_points   no point to range in the mode: the object is not published
//   objects_few_points       no used sensor has min_points points: published with FLAG_FEW_POINTS
//   objects_unknown_class    neither leaf nor stalk: not published
//   ranging_failed           range_object() threw (cannot for validated options): the object is not published
//   objects_fixed_weight     fused with the fixed lidar_weight although weights_topic is set (FLAG_FIXED_WEIGHT)
//   weights_missing, weights_unmatched   a frame that went out without its estimate / an estimate whose
//                            frame had already gone out or never came (dropped after max_pending_frames)
//   tracks_missing, tracks_unmatched     the same for the StalkTracks of tracks_topic
//   stalks_untracked         a stalk of a frame with its tracks that no track claims (track_id 0)
// Also: tf_static_transforms, frames_in, frames_out (+ frames_dropped = frames_in), leaves, stalks.
#include <cmath>
#include <cstdint>
#include <exception>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "corn_msgs/msg/CornFeatures.h"
#include "corn_msgs/msg/MotionEstimate.h"
#include "corn_msgs/msg/ObjectClass.h"
#include "corn_msgs/msg/ObjectPointsArray.h"
#include "corn_msgs/msg/StalkTracks.h"
#include "cornfusion/common/message_error.hpp"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/common/transform.hpp"
#include "cornfusion/projection/transform_tree.hpp"
#include "cornfusion/ranging/object_range.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/PointCloud2.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace cornfusion::ranging {

struct ObjectRangingParams {
  std::string input_topic = "/fusion/object_points";
  std::string output_topic = "/corn/features";
  std::string base_frame = "base_link";
  std::string mode = "fused";
  double lidar_weight = 0.5;
  std::string weights_topic;
  std::string tracks_topic;
  int max_pending_frames = 5;
  std::string viewing_origin = "sensor";
  double alpha_radius_m = 0.05;
  int min_points = 5;

  static void describe(runtime::ParamBinder<ObjectRangingParams>& p) {
    using P = ObjectRangingParams;
    p.field("input_topic", &P::input_topic, "screened object points (corn_msgs/ObjectPointsArray)");
    p.field("output_topic", &P::output_topic, "ranged leaves and stalks (corn_msgs/CornFeatures)");
    p.field("base_frame", &P::base_frame, "frame of the output (x forward, y left, z up)");
    p.field("mode", &P::mode, "points ranged: fused = LiDAR and depth with lidar_weight, lidar or depth alone")
        .choices({"fused", "lidar", "depth"});
    p.field("lidar_weight", &P::lidar_weight,
            "fused mode: fixed weight of the LiDAR's distance and centroid (depth: 1 - it) without confidence weights")
        .range(0.0, 1.0);
    p.field("weights_topic", &P::weights_topic,
            "fused mode: per-object confidence weights (corn_msgs/MotionEstimate, e.g. /fusion/motion); empty = fixed");
    p.field("tracks_topic", &P::tracks_topic,
            "stable stalk ids (corn_msgs/StalkTracks, e.g. /stalks/tracks) into each stalk's track_id; empty = track_id 0");
    p.field("max_pending_frames", &P::max_pending_frames,
            "frames waiting for their weights / tracks before they go out without (fixed weight, track_id 0)")
        .range(1, 100);
    p.field("viewing_origin", &P::viewing_origin,
            "distances from: sensor = the origin of the input's frame (camera), base_link = base_link's origin")
        .choices({"sensor", "base_link"});
    p.field("alpha_radius_m", &P::alpha_radius_m, "alpha-shape radius of the hull [m]").greater_than(0.0).max(100.0);
    p.field("min_points", &P::min_points, "fewer points per sensor = low confidence (FLAG_FEW_POINTS)").range(0, 1000000);
  }
};

namespace {

using Points = std::vector<Eigen::Vector3d>;
namespace flags = corn_msgs::msg::CornFeature_Constants;
namespace classes = corn_msgs::msg::ObjectClass_Constants;

enum class Mode { kFused, kLidar, kDepth };

Mode parse_mode(const std::string& m) {
  if (m == "lidar") return Mode::kLidar;
  if (m == "depth") return Mode::kDepth;
  return Mode::kFused;
}

geometry_msgs::msg::Point to_point(const Eigen::Vector3d& p) {
  geometry_msgs::msg::Point m;
  m.x(p.x());
  m.y(p.y());
  m.z(p.z());
  return m;
}

Eigen::Vector3d mean_of(const Points& v) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const auto& p : v) s += p;
  return s / static_cast<double>(v.size());
}

/// Which sensors an object is ranged with, and the LiDAR weight (the rules in the file comment).
struct Selection {
  bool lidar = false;
  bool depth = false;
  bool few = false;
  double lidar_weight = 0.0;
};

Selection select(Mode mode, std::size_t n_lidar, std::size_t n_depth, std::size_t min_points, double w) {
  const auto enough = [min_points](std::size_t n) { return n > 0 && n >= min_points; };
  Selection s;
  if (mode == Mode::kLidar) {
    s.lidar = n_lidar > 0;
  } else if (mode == Mode::kDepth) {
    s.depth = n_depth > 0;
  } else if (enough(n_lidar) || enough(n_depth)) {
    s.lidar = enough(n_lidar);
    s.depth = enough(n_depth);
  } else {
    s.lidar = n_lidar > 0;
    s.depth = n_depth > 0;
  }
  s.few = !((s.lidar && enough(n_lidar)) || (s.depth && enough(n_depth)));
  s.lidar_weight = s.lidar && s.depth ? w : (s.lidar ? 1.0 : 0.0);
  return s;
}

void set_extreme(const HullExtreme& e, geometry_msgs::msg::Point& point, double& depth_m) {
  point = to_point(e.point_base_link_m);
  depth_m = e.depth_m;
}

/// The CornFeature of one object from its selected points (base_link). @pre s.lidar || s.depth.
/// @throws std::invalid_argument as range_object().
corn_msgs::msg::CornFeature make_feature(const corn_msgs::msg::ObjectPoints& object, const Points& lidar,
                                         const Points& depth, const Selection& s, std::size_t min_points,
                                         const RangingOptions& ro) {
  Points used;
  if (s.lidar) used.insert(used.end(), lidar.begin(), lidar.end());
  if (s.depth) used.insert(used.end(), depth.begin(), depth.end());
  const ObjectRange r = range_object(used, ro);

  corn_msgs::msg::CornFeature f;
  f.id(object.instance_id());
  f.object_class(object.object_class());
  const Eigen::Vector3d& o = ro.origin_base_link_m;
  Eigen::Vector3d centroid = r.centroid_base_link_m;
  double mean_m = r.mean_forward_distance_m;
  if (s.lidar && s.depth) {  // per-object fusion with the fixed weight (DESIGN, corrected eq. 20)
    const double w = s.lidar_weight;
    centroid = w * mean_of(lidar) + (1.0 - w) * mean_of(depth);
    mean_m = centroid.x() - o.x();
  }
  f.mean_distance_m(mean_m);
  f.centroid(to_point(centroid));
  f.range_m((centroid - o).norm());
  f.lateral_m(centroid.y() - o.y());
  f.diameter_m(0.0);

  auto& h = f.hull();
  set_extreme(r.left, h.left(), h.left_distance_m());
  set_extreme(r.right, h.right(), h.right_distance_m());
  set_extreme(r.top, h.top(), h.top_distance_m());
  set_extreme(r.bottom, h.bottom(), h.bottom_distance_m());
  for (const Eigen::Vector2d& uv : largest_outer_ring_plane_m(r)) {
    geometry_msgs::msg::Point32 q;
    q.x(static_cast<float>(uv.x()));
    q.y(static_cast<float>(uv.y()));
    q.z(0.0f);
    h.hull().push_back(q);
  }
  h.alpha(ro.alpha_radius_m);

  const std::size_t n = used.size();
  f.confidence(s.few && min_points > 0 ? static_cast<double>(n) / static_cast<double>(min_points) : 1.0);
  f.lidar_weight(s.lidar_weight);
  f.lidar_points(static_cast<uint32_t>(s.lidar ? lidar.size() : 0));
  f.depth_points(static_cast<uint32_t>(s.depth ? depth.size() : 0));
  uint8_t fl = 0;
  if (s.lidar && !s.depth) fl |= flags::FLAG_LIDAR_ONLY;
  if (s.depth && !s.lidar) fl |= flags::FLAG_DEPTH_ONLY;
  if (s.few) fl |= flags::FLAG_FEW_POINTS;
  f.flags(fl);
  return f;
}

}  // namespace

class ObjectRanging : public runtime::Component {
 public:
  using Params = ObjectRangingParams;

  explicit ObjectRanging(const runtime::ComponentContext& ctx)
      : Component(ctx), p_(params<Params>()), mode_(parse_mode(p_.mode)) {
    ro_.alpha_radius_m = p_.alpha_radius_m;
    validate(ro_);
    out_ = publisher<corn_msgs::msg::CornFeatures>(p_.output_topic, runtime::Qos::reliable());
    subscribe<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched(),
                                        [this](std::shared_ptr<const tf2_msgs::msg::TFMessage> m) { on_tf(*m); });
    subscribe<corn_msgs::msg::ObjectPointsArray>(
        p_.input_topic, runtime::Qos::reliable(),
        [this](std::shared_ptr<const corn_msgs::msg::ObjectPointsArray> m) { on_objects(std::move(m)); });
    if (waits_for_weights()) {
      subscribe<corn_msgs::msg::MotionEstimate>(
          p_.weights_topic, runtime::Qos::reliable(),
          [this](std::shared_ptr<const corn_msgs::msg::MotionEstimate> m) { on_weights(std::move(m)); });
    }
    if (waits_for_tracks()) {
      subscribe<corn_msgs::msg::StalkTracks>(
          p_.tracks_topic, runtime::Qos::reliable(),
          [this](std::shared_ptr<const corn_msgs::msg::StalkTracks> m) { on_tracks(std::move(m)); });
    }
  }

 private:
  void on_tf(const tf2_msgs::msg::TFMessage& m) {
    for (const auto& t : m.transforms()) {
      try {
        const auto T = common::to_isometry(t.transform());
        if (!T) throw std::invalid_argument("not a rigid transform");
        tree_.set(t.header().frame_id(), t.child_frame_id(), *T);
        count("tf_static_transforms");
      } catch (const std::invalid_argument& e) {
        count("bad_transform");
        logger().warn("/tf_static '" + t.header().frame_id() + "' -> '" + t.child_frame_id() + "': " + e.what());
      }
    }
  }

  using ArrayPtr = std::shared_ptr<const corn_msgs::msg::ObjectPointsArray>;
  using EstimatePtr = std::shared_ptr<const corn_msgs::msg::MotionEstimate>;
  using TracksPtr = std::shared_ptr<const corn_msgs::msg::StalkTracks>;

  /// A frame and the side inputs of its stamp that have come so far.
  struct Pending {
    ArrayPtr objects;
    EstimatePtr weights;
    TracksPtr tracks;
  };

  bool waits_for_weights() const { return mode_ == Mode::kFused && !p_.weights_topic.empty(); }
  bool waits_for_tracks() const { return !p_.tracks_topic.empty(); }

  /// Ranges the frame of `stamp` if it and every side input it waits for are there.
  void try_complete(int64_t stamp) {
    const auto it = pending_.find(stamp);
    if (it == pending_.end()) return;
    const Pending& f = it->second;
    if (!f.objects || (waits_for_weights() && !f.weights) || (waits_for_tracks() && !f.tracks)) return;
    const Pending done = f;
    pending_.erase(it);
    range_frame(*done.objects, done.weights.get(), done.tracks.get());
  }

  /// Bounds the waiting: the oldest frames go out with what they have, side inputs without a frame are dropped.
  void trim() {
    std::size_t frames = 0;
    for (const auto& [stamp, f] : pending_) frames += f.objects ? 1 : 0;
    while (frames > static_cast<std::size_t>(p_.max_pending_frames)) {
      auto it = pending_.begin();
      while (!it->second.objects) ++it;
      const Pending oldest = it->second;
      pending_.erase(it);
      --frames;
      if (waits_for_weights() && !oldest.weights) count("weights_missing");
      if (waits_for_tracks() && !oldest.tracks) count("tracks_missing");
      range_frame(*oldest.objects, oldest.weights.get(), oldest.tracks.get());
    }
    while (pending_.size() - frames > static_cast<std::size_t>(p_.max_pending_frames)) {
      auto it = pending_.begin();
      while (it->second.objects) ++it;
      if (it->second.weights) count("weights_unmatched");
      if (it->second.tracks) count("tracks_unmatched");
      pending_.erase(it);
    }
  }

  void on_objects(ArrayPtr in) {
    count("frames_in");
    if (!waits_for_weights() && !waits_for_tracks()) {
      range_frame(*in, nullptr, nullptr);
      return;
    }
    const int64_t stamp = common::to_nanoseconds(in->header().stamp());
    pending_[stamp].objects = std::move(in);
    try_complete(stamp);
    trim();
  }

  void on_weights(EstimatePtr w) {
    const int64_t stamp = common::to_nanoseconds(w->header().stamp());
    pending_[stamp].weights = std::move(w);
    try_complete(stamp);
    trim();
  }

  void on_tracks(TracksPtr t) {
    const int64_t stamp = common::to_nanoseconds(t->header().stamp());
    pending_[stamp].tracks = std::move(t);
    try_complete(stamp);
    trim();
  }

  /// The stable id of this frame's stalk `stalk_id` (0: no track claims it, or no tracks).
  static uint32_t track_of(const corn_msgs::msg::StalkTracks* tracks, uint32_t stalk_id) {
    if (tracks == nullptr) return 0;
    for (const auto& t : tracks->tracks()) {
      if (t.stalk_id() != 0 && t.stalk_id() == stalk_id) return t.track_id();
    }
    return 0;
  }

  /// The LiDAR weight of an object from the frame's estimate, or nullopt (use the fixed one).
  static std::optional<double> weight_of(const corn_msgs::msg::MotionEstimate* w, uint32_t id) {
    if (w == nullptr) return std::nullopt;
    for (const auto& o : w->objects()) {
      if (o.instance_id() == id) {
        if (o.fusion_case() == corn_msgs::msg::ObjectWeight_Constants::CASE_NONE || !std::isfinite(o.lidar_weight())) {
          return std::nullopt;
        }
        return o.lidar_weight();
      }
    }
    return std::nullopt;
  }

  void range_frame(const corn_msgs::msg::ObjectPointsArray& in, const corn_msgs::msg::MotionEstimate* weights,
                   const corn_msgs::msg::StalkTracks* tracks) {
    const std::string& frame = in.header().frame_id();
    const auto T_base_in = tree_.lookup(p_.base_frame, frame);
    if (!T_base_in) {
      missing_extrinsics(frame);
      count("frames_dropped");
      return;
    }
    RangingOptions ro = ro_;
    if (p_.viewing_origin == "sensor") ro.origin_base_link_m = T_base_in->translation();

    corn_msgs::msg::CornFeatures out;
    out.header().stamp(in.header().stamp());
    out.header().frame_id(p_.base_frame);
    const auto min_points = static_cast<std::size_t>(p_.min_points);
    for (const auto& object : in.objects()) {
      const uint8_t cls = object.object_class();
      if (cls != classes::LEAF && cls != classes::STALK) {
        count("objects_unknown_class");
        continue;
      }
      const Points lidar = mode_ == Mode::kDepth ? Points{} : read(object.lidar_points(), frame, *T_base_in, "lidar");
      const Points depth = mode_ == Mode::kLidar ? Points{} : read(object.depth_points(), frame, *T_base_in, "depth");
      const std::optional<double> w = weight_of(weights, object.instance_id());
      const bool fixed = waits_for_weights() && !w;
      const Selection s = select(mode_, lidar.size(), depth.size(), min_points, w.value_or(p_.lidar_weight));
      if (!s.lidar && !s.depth) {
        count("objects_without_points");
        continue;
      }
      if (s.few) count("objects_few_points");
      try {
        auto f = make_feature(object, lidar, depth, s, min_points, ro);
        if (fixed && s.lidar && s.depth) {
          f.flags(static_cast<uint8_t>(f.flags() | flags::FLAG_FIXED_WEIGHT));
          count("objects_fixed_weight");
        }
        if (cls == classes::LEAF) {
          out.leaves().push_back(std::move(f));
          count("leaves");
        } else {
          if (tracks != nullptr) {
            f.track_id(track_of(tracks, f.id()));
            if (f.track_id() == 0) count("stalks_untracked");
          }
          out.stalks().push_back(std::move(f));
          count("stalks");
        }
      } catch (const std::exception& e) {
        count("ranging_failed");
        logger().warn("object " + std::to_string(object.instance_id()) + ": " + e.what());
      }
    }
    out_.publish(std::move(out));
    count("frames_out");
  }

  /// A cloud's finite points in base_frame; empty (counted) if it cannot be read or placed.
  Points read(const sensor_msgs::msg::PointCloud2& cloud, const std::string& array_frame,
              const Eigen::Isometry3d& T_base_array, const std::string& sensor) {
    common::XyzPoints xyz;
    try {
      xyz = common::read_xyz(cloud);
    } catch (const common::MessageError& e) {
      count("malformed_" + sensor + "_" + common::to_string(e.code()));
      logger().warn(sensor + " points: " + e.what());
      return {};
    }
    if (xyz.dropped_non_finite > 0) count(sensor + "_non_finite", xyz.dropped_non_finite);
    Eigen::Isometry3d T = T_base_array;
    const std::string& frame = cloud.header().frame_id();
    if (!frame.empty() && frame != array_frame) {
      const auto T_cloud = tree_.lookup(p_.base_frame, frame);
      if (!T_cloud) {
        missing_extrinsics(frame);
        return {};
      }
      T = *T_cloud;
    }
    Points out;
    out.reserve(xyz.points.size());
    for (const Eigen::Vector3f& p : xyz.points) out.push_back(T * p.cast<double>());
    return out;
  }

  /// Counts every miss; warns once per frame name (the stage may start before /tf_static arrives).
  void missing_extrinsics(const std::string& frame) {
    count("extrinsics_missing");
    if (warned_frames_.insert(frame).second) {
      logger().warn("no /tf_static path from '" + frame + "' to '" + p_.base_frame + "' (yet): not ranged");
    }
  }

  Params p_;
  Mode mode_;
  RangingOptions ro_;
  projection::TransformTree tree_;
  std::set<std::string> warned_frames_;
  std::map<int64_t, Pending> pending_;  ///< by stamp: frames and side inputs waiting for each other
  runtime::Publisher<corn_msgs::msg::CornFeatures> out_;
};

}  // namespace cornfusion::ranging

CORNFUSION_REGISTER_COMPONENT(cornfusion::ranging::ObjectRanging)
