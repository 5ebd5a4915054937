// cornfusion::projection::ContourScreening (DESIGN §5 step 7, paper 2.1 / 2.3): the synchronised frame's
// LiDAR scan projected into the camera (extrinsics from /tf_static, intrinsics from the camera info, FOV
// matched), then per leaf / stalk instance the LiDAR points and depth pixels inside its contours, reduced to
// their main Euclidean cluster (projection.hpp, screening.hpp; docs/algorithms/sync_projection.md).
//
// In:  /fusion/sync/lidar/points, /fusion/sync/depth, /fusion/sync/camera_info, /fusion/sync/instances (the
//      FusionSync outputs: one frame = the four with the same stamp), /tf_static (tf2_msgs/TFMessage, latched).
// Out: /fusion/object_points (corn_msgs/ObjectPointsArray): header = the reference stamp and the camera's
//      optical frame; per instance (input order) its id, class, LiDAR and depth points (float32 x, y, z in
//      the camera optical frame; each cloud's header the same).
// Bad input never stops the stage; it is counted and the frame goes out with what could be used:
//   malformed_lidar_<code> / lidar_non_finite / extrinsics_missing / bad_extrinsics -> no LiDAR points;
//   malformed_depth_<code> / depth_mismatch / depth_no_valid_pixels              -> no depth points;
//   bad_intrinsics, malformed_instances_<code>, instance_mismatch -> an ObjectPointsArray without objects;
//   frame_incomplete / frame_late_part / frame_duplicate_part (stamp joiner), bad_transform (a /tf_static entry
//   that is not a rigid transform). Also: tf_static_transforms (entries taken), lidar_behind_camera,
//   lidar_outside_fov, lidar_points_occluded, lidar_points_on_gap_fill (lidar_drop_on_gap_fill),
//   lidar_points_off_depth_cluster / lidar_points_without_depth_cluster (the depth gate: outside the Z_C range of the
//   object's kept depth points / the object has no kept depth cluster), *_points_dropped_by_clustering, frames_in /
//   frames_out,
//   objects_depth_unmeasured / depth_points_dropped_unmeasured (an object with valid depth on less than
//   min_depth_coverage of its contour interior: its depth points are dropped, its LiDAR points counted as on depth
//   holes), lidar_points_dropped_on_depth_hole (LiDAR points on depth holes that lidar_keep_on_depth_hole drops; they
//   are not counted as clustered away).
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include <Eigen/Geometry>

#include "corn_msgs/msg/InstanceArray.h"
#include "corn_msgs/msg/ObjectPointsArray.h"
#include "cornfusion/common/camera_info.hpp"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/instances.hpp"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/common/transform.hpp"
#include "cornfusion/projection/camera_model.hpp"
#include "cornfusion/projection/errors.hpp"
#include "cornfusion/projection/projection.hpp"
#include "cornfusion/projection/screening.hpp"
#include "cornfusion/projection/transform_tree.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "cornfusion/sync/stamp_joiner.hpp"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/PointCloud2.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace cornfusion::projection {

namespace {

using CloudPtr = std::shared_ptr<const sensor_msgs::msg::PointCloud2>;
using ImagePtr = std::shared_ptr<const sensor_msgs::msg::Image>;
using InfoPtr = std::shared_ptr<const sensor_msgs::msg::CameraInfo>;
using InstancesPtr = std::shared_ptr<const corn_msgs::msg::InstanceArray>;

struct FrameParts {
  CloudPtr cloud;
  ImagePtr depth;
  InfoPtr info;
  InstancesPtr instances;
  bool complete() const { return cloud && depth && info && instances; }
};

template <typename P>
bool store_once(std::shared_ptr<const P>& slot, std::shared_ptr<const P> part) {
  if (slot) return false;
  slot = std::move(part);
  return true;
}

}  // namespace

/// Synchronised frames waiting for a missing part (the sync publishes a frame's four messages together).
constexpr std::size_t kMaxPartialFrames = 8;

class ContourScreening : public runtime::Component {
 public:
  using Params = ScreeningParams;

  explicit ContourScreening(const runtime::ComponentContext& ctx)
      : Component(ctx), p_(params<Params>()), joiner_(kMaxPartialFrames, 1'000'000'000) {
    validate(p_);
    out_ = publisher<corn_msgs::msg::ObjectPointsArray>("/fusion/object_points", runtime::Qos::reliable());
    const auto sensor = runtime::Qos::reliable();  // FusionSync's outputs are reliable
    subscribe<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched(),
                                        [this](std::shared_ptr<const tf2_msgs::msg::TFMessage> m) { on_tf(*m); });
    subscribe<sensor_msgs::msg::PointCloud2>("/fusion/sync/lidar/points", sensor, [this](CloudPtr m) {
      part(m->header(), [&m](FrameParts& f) { return store_once(f.cloud, m); });
    });
    subscribe<sensor_msgs::msg::Image>("/fusion/sync/depth", sensor, [this](ImagePtr m) {
      part(m->header(), [&m](FrameParts& f) { return store_once(f.depth, m); });
    });
    subscribe<sensor_msgs::msg::CameraInfo>("/fusion/sync/camera_info", sensor, [this](InfoPtr m) {
      part(m->header(), [&m](FrameParts& f) { return store_once(f.info, m); });
    });
    subscribe<corn_msgs::msg::InstanceArray>("/fusion/sync/instances", sensor, [this](InstancesPtr m) {
      part(m->header(), [&m](FrameParts& f) { return store_once(f.instances, m); });
    });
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
        count("bad_transform");
        logger().warn("/tf_static '" + t.header().frame_id() + "' -> '" + t.child_frame_id() + "': " + e.what());
      }
    }
  }

  template <typename Store>
  void part(const std_msgs::msg::Header& h, Store&& store) {
    auto done = joiner_.add(common::to_nanoseconds(h.stamp()), std::forward<Store>(store));
    for (const auto& [name, n] : joiner_.take_counters()) count("frame_" + name, n);
    if (done) process(done->second);
  }

  void process(const FrameParts& f) {
    count("frames_in");
    corn_msgs::msg::ObjectPointsArray out;
    out.header().stamp(f.cloud->header().stamp());
    out.header().frame_id(f.info->header().frame_id());

    // Camera: without it nothing can be screened.
    std::optional<CameraModel> cam;
    try {
      cam = make_camera_model(common::intrinsics_from_camera_info(*f.info));
      if (!rays_ || rays_->camera() != *cam) rays_ = std::make_unique<DepthRays>(*cam);
    } catch (const common::MessageError& e) {
      fail(std::string("bad_intrinsics"), e.what());
    } catch (const ProjectionError& e) {
      fail(to_string(e.code()), e.what());
    }
    std::optional<common::InstanceSet> instances;
    try {
      instances = common::from_msg(*f.instances);
    } catch (const common::MessageError& e) {
      fail(std::string("malformed_instances_") + common::to_string(e.code()), e.what());
    }
    if (!cam || !instances) {
      publish(std::move(out));
      return;
    }

    const ImagePoints lidar = project_lidar(*f.cloud, f.info->header().frame_id(), *cam);
    cv::Mat depth;
    try {
      depth = common::to_mat(*f.depth);
    } catch (const common::MessageError& e) {
      fail(std::string("malformed_depth_") + common::to_string(e.code()), e.what());
    }
    ScreeningResult r;
    try {
      try {
        r = screen(lidar, depth, *rays_, *instances, p_);
      } catch (const ProjectionError& e) {
        if (e.code() != ProjectionErrorCode::kDepthMismatch) throw;
        fail(to_string(e.code()), e.what());
        r = screen(lidar, cv::Mat(), *rays_, *instances, p_);  // go on with the LiDAR alone
      }
    } catch (const ProjectionError& e) {
      fail(to_string(e.code()), e.what());
      publish(std::move(out));
      return;
    }
    if (!depth.empty() && r.depth_valid_pixels == 0) count("depth_no_valid_pixels");
    if (r.instances_without_contour > 0) count("instances_without_contour", r.instances_without_contour);

    std_msgs::msg::Header ch = out.header();
    for (const ObjectScreening& o : r.objects) {
      corn_msgs::msg::ObjectPoints m;
      m.instance_id(o.instance_id);
      m.object_class(static_cast<uint8_t>(o.object_class));
      m.lidar_points(common::make_xyz_cloud(ch, o.lidar_points_m));
      m.depth_points(common::make_xyz_cloud(ch, o.depth_points_m));
      count("lidar_points_occluded", o.lidar_occluded);
      count("lidar_points_on_gap_fill", o.lidar_on_gap_fill);
      count("lidar_points_off_depth_cluster", o.lidar_off_depth);
      count("lidar_points_without_depth_cluster", o.lidar_without_depth);
      count("lidar_points_dropped_by_clustering",
            o.lidar_inside - o.lidar_occluded - o.lidar_on_gap_fill - o.lidar_off_depth - o.lidar_without_depth -
                o.lidar_points_m.size() - o.lidar_dropped_on_hole);
      count("lidar_points_dropped_on_depth_hole", o.lidar_dropped_on_hole);
      if (o.depth_unmeasured) {
        count("objects_depth_unmeasured");
        count("depth_points_dropped_unmeasured", o.depth_inside);
      } else {
        count("depth_points_dropped_by_clustering", o.depth_inside - o.depth_points_m.size());
      }
      out.objects().push_back(std::move(m));
    }
    publish(std::move(out));
  }

  /// The scan's points in the image; empty (counted) when the cloud is malformed or the extrinsics are missing.
  ImagePoints project_lidar(const sensor_msgs::msg::PointCloud2& cloud, const std::string& camera_frame,
                            const CameraModel& cam) {
    common::XyzPoints xyz;
    try {
      xyz = common::read_xyz(cloud);
    } catch (const common::MessageError& e) {
      fail(std::string("malformed_lidar_") + common::to_string(e.code()), e.what());
      return {};
    }
    if (xyz.dropped_non_finite > 0) count("lidar_non_finite", xyz.dropped_non_finite);
    const auto T = tree_.lookup(camera_frame, cloud.header().frame_id());
    if (!T) {
      fail("extrinsics_missing", "no /tf_static path from '" + cloud.header().frame_id() + "' to '" + camera_frame + "'");
      return {};
    }
    try {
      ProjectionOptions o;
      o.min_depth_m = p_.lidar_min_z_m;
      ImagePoints img = project_points(xyz.points, *T, cam, o);
      count("lidar_behind_camera", img.behind_camera);
      count("lidar_outside_fov", img.outside_fov);
      return img;
    } catch (const ProjectionError& e) {
      fail(to_string(e.code()), e.what());
      return {};
    }
  }

  void fail(const std::string& counter, const std::string& why) {
    count(counter);
    logger().warn(why);
  }

  void publish(corn_msgs::msg::ObjectPointsArray&& m) {
    out_.publish(std::move(m));
    count("frames_out");
  }

  Params p_;
  sync::StampJoiner<FrameParts> joiner_;
  TransformTree tree_;
  std::unique_ptr<DepthRays> rays_;
  runtime::Publisher<corn_msgs::msg::ObjectPointsArray> out_;
};

}  // namespace cornfusion::projection

CORNFUSION_REGISTER_COMPONENT(cornfusion::projection::ContourScreening)
