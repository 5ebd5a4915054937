// cornfusion::stalks::StalkClustering (DESIGN §5 step 12, paper 2.4): per frame, the stalk-class objects of
// ContourScreening's output clustered with FILL-DBSCAN (fill_dbscan.hpp), so that the segments of one
// plant's stalk, split by occluding leaves into several instances, become one stalk
// (docs/algorithms/stalks.md, "The StalkClustering component").
//
// In:  input_topic (default /fusion/object_points, corn_msgs/ObjectPointsArray; points in header.frame_id),
//      /tf_static (tf2_msgs/TFMessage, latched): the up vector is base_frame's z axis expressed in the
//      points' frame, R_points_base · z_base.
// Out: stalks_topic (default /stalks/clusters, corn_msgs/StalkArray): per frame, the stalks found (fragment ids,
//      centre in the points' frame, diameter, extent, point count), the up vector used and the stalk instances that
//      had points to cluster (instance_ids_in; what the Evaluator scores against the truth); every frame goes out.
//      method: fill_dbscan (the paper's) or dbscan_3d (plain DBSCAN in 3D of all the stalk points, the baseline
//      of paper 3.3: a stalk split by a leaf stays in pieces).
//      output_topic (default /stalks/objects, corn_msgs/ObjectPointsArray): the same header; the objects in
//      input order, every non-stalk object unchanged, each stalk once, at the place of its first instance:
//      instance_id = the smallest instance id of its fragments (ObjectPoints has no field for the others),
//      lidar_points / depth_points = its member points of each sensor (float32 x, y, z, the array's header);
//      with points: depth (lidar), the other sensor's points of its instances are carried along unclustered.
//      Stalk points FILL-DBSCAN finds to be noise are dropped, and so are instances none of whose
//      clustered points is in a stalk.
// Bad input never stops the stage; the frame still goes out:
//   extrinsics_missing (no /tf_static path from the points' frame to base_frame), stalks_<code>
//   (StalksError from fill_dbscan) -> the stalk objects are dropped, the leaves go out;
//   malformed_points_<code> (a cloud that cannot be read) -> that cloud contributes no points;
//   non_finite_points (dropped), bad_transform (a /tf_static entry that is not a rigid transform).
// Also: tf_static_transforms, frames_in / frames_out, stalk_instances_in, stalk_instances_without_points,
//   stalks_out, stalk_fragments_merged (instances in - stalks out, over stalks with > 1 instance),
//   stalk_points_dropped (noise), stalk_instances_split (an instance whose segments went to different
//   stalks: both keep its place, their instance ids may repeat), leaves_passed.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "corn_msgs/msg/ObjectClass.h"
#include "corn_msgs/msg/ObjectPointsArray.h"
#include "corn_msgs/msg/StalkArray.h"
#include "cornfusion/common/base_binder.hpp"
#include "cornfusion/common/message_error.hpp"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/transform.hpp"
#include "cornfusion/projection/transform_tree.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "cornfusion/stalks/error.hpp"
#include "cornfusion/stalks/fill_dbscan.hpp"
#include "tf2_msgs/msg/TFMessage.h"

namespace cornfusion::stalks {

/// StalkClustering's parameters: the FILL-DBSCAN ones (FillDbscanParams, same names and constraints) plus
/// the wiring.
struct StalkClusteringParams : FillDbscanParams {
  std::string input_topic = "/fusion/object_points";  ///< ContourScreening's output
  std::string output_topic = "/stalks/objects";
  std::string stalks_topic = "/stalks/clusters";
  /// "fill_dbscan" (paper 2.4) or "dbscan_3d" (plain 3D DBSCAN of all the stalk points: the baseline).
  std::string method = "fill_dbscan";
  /// Which of an object's points are clustered: "depth" (the paper's), "lidar", or "both" together.
  std::string points = "depth";
  /// Where the up (anti-gravity) vector comes from: "base_link", the z axis of base_frame through the
  /// extrinsics (a level robot). Gravity from the IMU (a tilted robot) is a later option.
  std::string up_source = "base_link";
  /// The robot frame whose z axis is up.
  std::string base_frame = "base_link";

  template <typename B>
  static void describe(B& p) {
    using P = StalkClusteringParams;
    common::describe_base<P, FillDbscanParams>(p);
    p.field("input_topic", &P::input_topic, "ObjectPointsArray in (ContourScreening's output)");
    p.field("output_topic", &P::output_topic, "ObjectPointsArray out: one object per stalk, leaves unchanged");
    p.field("stalks_topic", &P::stalks_topic, "StalkArray out: the stalks (fragments, centre, diameter) per frame");
    p.field("method", &P::method,
            "fill_dbscan (paper 2.4) or dbscan_3d (plain 3D DBSCAN with segment_eps_m / segment_min_points: the baseline)")
        .choices({"fill_dbscan", "dbscan_3d"});
    p.field("points", &P::points, "which points of an object to cluster").choices({"depth", "lidar", "both"});
    p.field("up_source", &P::up_source, "up vector: base_frame's z axis through /tf_static").choices({"base_link"});
    p.field("base_frame", &P::base_frame, "robot frame whose z axis is up");
  }

  FillDbscanParams fill() const { return *this; }
};

namespace {

constexpr uint8_t kStalk = corn_msgs::msg::ObjectClass_Constants::STALK;

enum class Sensor : uint8_t { kLidar, kDepth };

}  // namespace

class StalkClustering : public runtime::Component {
 public:
  using Params = StalkClusteringParams;

  explicit StalkClustering(const runtime::ComponentContext& ctx) : Component(ctx), p_(params<Params>()) {
    validate(p_.fill());
    use_lidar_ = p_.points != "depth";
    use_depth_ = p_.points != "lidar";
    out_ = publisher<corn_msgs::msg::ObjectPointsArray>(p_.output_topic, runtime::Qos::reliable());
    stalks_out_ = publisher<corn_msgs::msg::StalkArray>(p_.stalks_topic, runtime::Qos::reliable());
    subscribe<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched(),
                                        [this](std::shared_ptr<const tf2_msgs::msg::TFMessage> m) { on_tf(*m); });
    subscribe<corn_msgs::msg::ObjectPointsArray>(
        p_.input_topic, runtime::Qos::reliable(),
        [this](std::shared_ptr<const corn_msgs::msg::ObjectPointsArray> m) { on_objects(*m); });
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
        fail("bad_transform",
             "/tf_static '" + t.header().frame_id() + "' -> '" + t.child_frame_id() + "': " + e.what());
      }
    }
  }

  /// The stalk points of one frame, per point its instance and sensor; the points of the sensor not
  /// clustered (points: depth or lidar), per instance, carried along unclustered.
  struct StalkPoints {
    std::vector<Eigen::Vector3d> points;
    std::vector<uint32_t> instance;
    std::vector<Sensor> sensor;
    std::map<uint32_t, std::vector<Eigen::Vector3f>> carried;
  };

  /// The finite points of a cloud; none (counted) if it cannot be read.
  std::vector<Eigen::Vector3f> read(const sensor_msgs::msg::PointCloud2& cloud, uint32_t id) {
    try {
      common::XyzPoints xyz = common::read_xyz(cloud);
      if (xyz.dropped_non_finite > 0) count("non_finite_points", xyz.dropped_non_finite);
      return std::move(xyz.points);
    } catch (const common::MessageError& e) {
      fail(std::string("malformed_points_") + common::to_string(e.code()),
           "instance " + std::to_string(id) + ": " + e.what());
      return {};
    }
  }

  void add_cloud(const sensor_msgs::msg::PointCloud2& cloud, uint32_t id, Sensor s, bool clustered, StalkPoints& into) {
    std::vector<Eigen::Vector3f> pts = read(cloud, id);
    if (!clustered) {
      auto& c = into.carried[id];
      c.insert(c.end(), pts.begin(), pts.end());
      return;
    }
    for (const Eigen::Vector3f& q : pts) {
      into.points.push_back(q.cast<double>());
      into.instance.push_back(id);
      into.sensor.push_back(s);
    }
  }

  void on_objects(const corn_msgs::msg::ObjectPointsArray& in) {
    count("frames_in");
    corn_msgs::msg::ObjectPointsArray out;
    out.header(in.header());

    StalkPoints sp;
    std::vector<std::size_t> stalk_objects;  // indices into in.objects()
    for (std::size_t i = 0; i < in.objects().size(); ++i) {
      const auto& o = in.objects()[i];
      if (o.object_class() != kStalk) continue;
      stalk_objects.push_back(i);
      const std::size_t before = sp.points.size();
      add_cloud(o.lidar_points(), o.instance_id(), Sensor::kLidar, use_lidar_, sp);
      add_cloud(o.depth_points(), o.instance_id(), Sensor::kDepth, use_depth_, sp);
      if (sp.points.size() == before) count("stalk_instances_without_points");
    }
    count("stalk_instances_in", stalk_objects.size());

    corn_msgs::msg::StalkArray stalks;
    stalks.header(in.header());
    stalks.method(p_.method);
    const std::set<uint32_t> with_points(sp.instance.begin(), sp.instance.end());  // the instances to cluster
    stalks.instance_ids_in(std::vector<uint32_t>(with_points.begin(), with_points.end()));
    // Per stalk object: the merged object to emit at its place (or nothing).
    std::map<std::size_t, std::vector<corn_msgs::msg::ObjectPoints>> merged;
    if (!sp.points.empty()) {
      const auto T = tree_.lookup(in.header().frame_id(), p_.base_frame);
      if (!T) {
        fail("extrinsics_missing", "no /tf_static path from '" + in.header().frame_id() + "' to '" + p_.base_frame +
                                       "': the frame's stalks are dropped");
      } else {
        const Eigen::Vector3d up = T->linear() * Eigen::Vector3d::UnitZ();
        stalks.up().x(up.x());
        stalks.up().y(up.y());
        stalks.up().z(up.z());
        try {
          merged = cluster(in, stalk_objects, sp, up, stalks);
        } catch (const StalksError& e) {
          fail(std::string("stalks_") + to_string(e.code()), e.what());
        }
      }
    }

    for (std::size_t i = 0; i < in.objects().size(); ++i) {
      const auto& o = in.objects()[i];
      if (o.object_class() != kStalk) {
        out.objects().push_back(o);
        count("leaves_passed");
      } else if (auto it = merged.find(i); it != merged.end()) {
        for (auto& s : it->second) out.objects().push_back(std::move(s));
      }
    }
    out_.publish(std::move(out));
    stalks_out_.publish(std::move(stalks));
    count("frames_out");
  }

  /// FILL-DBSCAN over the frame's stalk points: the merged stalk objects, keyed by the index of the input
  /// object of their first fragment.
  std::map<std::size_t, std::vector<corn_msgs::msg::ObjectPoints>> cluster(
      const corn_msgs::msg::ObjectPointsArray& in, const std::vector<std::size_t>& stalk_objects, const StalkPoints& sp,
      const Eigen::Vector3d& up, corn_msgs::msg::StalkArray& stalks) {
    const FillDbscanResult r = p_.method == "dbscan_3d" ? dbscan_3d_stalks(sp.points, sp.instance, up, p_.fill())
                                                        : fill_dbscan(sp.points, sp.instance, up, p_.fill());
    if (r.num_non_finite > 0) count("non_finite_points", r.num_non_finite);
    std::map<std::size_t, std::vector<corn_msgs::msg::ObjectPoints>> merged;
    std::size_t kept = 0;
    std::set<uint32_t> carried_to;  // instances whose carried points went out
    for (const Stalk& s : r.stalks) {
      if (s.mask_ids.empty()) continue;
      const uint32_t id = s.mask_ids.front();  // ascending: the smallest
      // Its place: the first input object whose instance is one of its fragments.
      std::size_t first = in.objects().size();
      for (std::size_t i : stalk_objects) {
        if (std::binary_search(s.mask_ids.begin(), s.mask_ids.end(), in.objects()[i].instance_id())) {
          first = i;
          break;
        }
      }
      std::vector<Eigen::Vector3f> lidar, depth;
      for (std::size_t k : s.point_indices) {
        (sp.sensor[k] == Sensor::kLidar ? lidar : depth).push_back(sp.points[k].cast<float>());
      }
      // The other sensor's points of its instances, to the first stalk that holds the instance.
      std::vector<Eigen::Vector3f>& other = use_lidar_ ? depth : lidar;
      for (uint32_t m : s.mask_ids) {
        if (carried_to.insert(m).second) {
          if (auto c = sp.carried.find(m); c != sp.carried.end())
            other.insert(other.end(), c->second.begin(), c->second.end());
        }
      }
      kept += s.point_indices.size();
      corn_msgs::msg::ObjectPoints o;
      o.instance_id(id);
      o.object_class(kStalk);
      o.lidar_points(common::make_xyz_cloud(in.header(), lidar));
      o.depth_points(common::make_xyz_cloud(in.header(), depth));
      merged[first].push_back(std::move(o));  // two stalks share a place if an instance was split
      corn_msgs::msg::Stalk st;
      st.id(id);
      st.fragment_ids(s.mask_ids);
      st.centre().x(s.centre_m.x());
      st.centre().y(s.centre_m.y());
      st.centre().z(s.centre_m.z());
      st.diameter_m(s.diameter_m);
      st.height_min_m(s.height_min_m);
      st.height_max_m(s.height_max_m);
      st.num_points(static_cast<uint32_t>(s.num_points()));
      st.num_segments(static_cast<uint32_t>(s.num_segments));
      stalks.stalks().push_back(std::move(st));
      count("stalks_out");
      if (s.mask_ids.size() > 1) count("stalk_fragments_merged", s.mask_ids.size() - 1);
    }
    count("stalk_points_dropped", sp.points.size() - r.num_non_finite - kept);
    // An instance whose segments went to different stalks (then their instance ids may repeat).
    std::map<uint32_t, int> stalks_of_instance;
    for (const Stalk& s : r.stalks) {
      for (uint32_t id : s.mask_ids) ++stalks_of_instance[id];
    }
    for (const auto& [id, n] : stalks_of_instance) {
      if (n > 1) count("stalk_instances_split");
    }
    return merged;
  }

  void fail(const std::string& counter, const std::string& why) {
    count(counter);
    logger().warn(why);
  }

  Params p_;
  bool use_lidar_ = false, use_depth_ = true;
  projection::TransformTree tree_;
  runtime::Publisher<corn_msgs::msg::ObjectPointsArray> out_;
  runtime::Publisher<corn_msgs::msg::StalkArray> stalks_out_;
};

}  // namespace cornfusion::stalks

CORNFUSION_REGISTER_COMPONENT(cornfusion::stalks::StalkClustering)
