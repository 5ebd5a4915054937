// The ContourScreening component (loaded by class name, container without DDS): a synchronised frame of a
// known scene (a leaf square 1 m in front of the camera, a wall 3 m behind it, LiDAR points on both) gives
// the leaf's points per sensor; each bad input is counted and the stage goes on; and the chain FusionSync ->
// ContourScreening from raw sensor topics ends in /fusion/object_points under the LiDAR stamp.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "corn_msgs/msg/InstanceArray.h"
#include "corn_msgs/msg/ObjectPointsArray.h"
#include "cornfusion/common/camera_info.hpp"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/instances.hpp"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace {

using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ComponentOptions;
using cornfusion::runtime::Container;
using cornfusion::runtime::ContainerOptions;
using cornfusion::runtime::Publisher;
using cornfusion::runtime::Qos;
namespace cc = cornfusion::common;

constexpr const char* kClass = "cornfusion::projection::ContourScreening";
constexpr const char* kSync = "cornfusion::sync::FusionSync";
constexpr int64_t kT0 = 1'000'000'000'000;
constexpr int kW = 160, kH = 120;
const Eigen::Vector3d kLidarInBase(0.1, 0.0, 0.46), kCameraInBase(0.2, 0.0, 0.38);

std_msgs::msg::Header header(int64_t t, const std::string& frame) {
  std_msgs::msg::Header h;
  h.stamp(cc::from_nanoseconds(t));
  h.frame_id(frame);
  return h;
}

/// base_link -> camera optical: z_opt = x_base, x_opt = -y_base, y_opt = -z_base.
Eigen::Matrix3d R_base_optical() {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitX();
  return R;
}

geometry_msgs::msg::TransformStamped transform(const std::string& child, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  geometry_msgs::msg::TransformStamped m;
  m.header(header(kT0, "base_link"));
  m.child_frame_id(child);
  const Eigen::Quaterniond q(R);
  m.transform().rotation().w(q.w());
  m.transform().rotation().x(q.x());
  m.transform().rotation().y(q.y());
  m.transform().rotation().z(q.z());
  m.transform().translation().x(t.x());
  m.transform().translation().y(t.y());
  m.transform().translation().z(t.z());
  return m;
}

/// The scene of one frame. Camera: 160 x 120, f = 100 px, c = (80, 60). Leaf square pixels [70, 90] x [50, 70]
/// at 1 m (base x = 1.2); the wall at 3 m. LiDAR: the leaf at base x = 1.2 on a 1 cm grid (21 x 21 points),
/// plus 4 wall points at 3 m seen through the contour, plus 10 points behind the robot.
struct Scene {
  cc::CameraIntrinsics k;
  cv::Mat depth_mm = cv::Mat(kH, kW, CV_16UC1, cv::Scalar(3000));
  std::vector<Eigen::Vector3f> lidar_points;
  Scene() {
    k.width = kW;
    k.height = kH;
    k.fx_px = k.fy_px = 100.0;
    k.cx_px = 80.0;
    k.cy_px = 60.0;
    k.distortion_model = "plumb_bob";
    k.distortion.assign(5, 0.0);
    depth_mm(cv::Rect(70, 50, 21, 21)).setTo(1000);
    for (int i = 0; i <= 20; ++i) {
      for (int j = 0; j <= 20; ++j) {
        const Eigen::Vector3d base(1.2, -0.1 + 0.01 * i, 0.28 + 0.01 * j);
        lidar_points.push_back((base - kLidarInBase).cast<float>());
      }
    }
    for (double y : {-0.05, 0.05}) {
      for (double z : {-0.05, 0.05}) {  // optical (x, y) = (-y, -z) at 3 m: inside the contour's view cone
        const Eigen::Vector3d base = kCameraInBase + 3.0 * Eigen::Vector3d(1.0, y, z);
        lidar_points.push_back((base - kLidarInBase).cast<float>());
      }
    }
    for (int i = 0; i < 10; ++i) lidar_points.emplace_back(-1.0f, 0.1f * static_cast<float>(i), 0.0f);
  }
  corn_msgs::msg::InstanceArray instances(int64_t t, bool with_contour = true) const {
    cc::InstanceSet set;
    set.image_width = kW;
    set.image_height = kH;
    set.source = "test";
    cc::Instance in;
    in.id = 7;
    in.object_class = cc::ObjectClass::kLeaf;
    in.score = 0.9f;
    in.box = cv::Rect(70, 50, 21, 21);
    if (with_contour) in.contours = {{{70, 50}, {90, 50}, {90, 70}, {70, 70}}};
    set.instances.push_back(in);
    return cc::to_msg(set, header(t, "camera_color_optical_frame"));
  }
};

constexpr std::size_t kLeafLidar = 21 * 21;
constexpr std::size_t kLeafDepth = 11 * 11;  // stride 2 over [70, 90]^2

/// Publishes either the synchronised topics (direct) or the raw sensor topics (chain), and /tf_static.
class Source : public cornfusion::runtime::Component {
 public:
  Source(const ComponentContext& ctx, bool raw) : Component(ctx) {
    const auto q = Qos::reliable();
    lidar = publisher<sensor_msgs::msg::PointCloud2>(raw ? "/lidar/points" : "/fusion/sync/lidar/points", q);
    depth = publisher<sensor_msgs::msg::Image>(raw ? "/camera/aligned_depth_to_color/image_raw" : "/fusion/sync/depth", q);
    info = publisher<sensor_msgs::msg::CameraInfo>(raw ? "/camera/color/camera_info" : "/fusion/sync/camera_info", q);
    instances = publisher<corn_msgs::msg::InstanceArray>(raw ? "/leaves/checked" : "/fusion/sync/instances", q);
    if (raw) imu = publisher<sensor_msgs::msg::Imu>("/imu/data", q);
    tf = publisher<tf2_msgs::msg::TFMessage>("/tf_static", Qos::latched());
  }
  void publish_tf() {
    tf2_msgs::msg::TFMessage m;
    m.transforms().push_back(transform("lidar_link", Eigen::Matrix3d::Identity(), kLidarInBase));
    m.transforms().push_back(transform("camera_color_optical_frame", R_base_optical(), kCameraInBase));
    tf.publish(std::move(m));
  }
  /// One frame stamped t; `edit` may spoil any message before it is sent.
  template <typename Edit>
  void frame(const Scene& s, int64_t t, Edit&& edit) {
    auto cloud = cc::make_xyz_cloud(header(t, "lidar_link"), s.lidar_points);
    auto d = cc::from_mat(s.depth_mm, "16UC1", header(t, "camera_color_optical_frame"));
    auto ci = cc::to_camera_info(s.k, header(t, "camera_color_optical_frame"));
    auto ia = s.instances(t);
    edit(cloud, d, ci, ia);
    depth.publish(std::move(d));
    info.publish(std::move(ci));
    instances.publish(std::move(ia));
    lidar.publish(std::move(cloud));
  }
  void frame(const Scene& s, int64_t t) {
    frame(s, t, [](auto&, auto&, auto&, auto&) {});
  }

  Publisher<sensor_msgs::msg::PointCloud2> lidar;
  Publisher<sensor_msgs::msg::Image> depth;
  Publisher<sensor_msgs::msg::CameraInfo> info;
  Publisher<corn_msgs::msg::InstanceArray> instances;
  Publisher<sensor_msgs::msg::Imu> imu;
  Publisher<tf2_msgs::msg::TFMessage> tf;
};

struct Recorded {
  std::mutex mutex;
  std::vector<std::shared_ptr<const corn_msgs::msg::ObjectPointsArray>> out;
  std::size_t size() {
    std::lock_guard<std::mutex> lock(mutex);
    return out.size();
  }
  std::shared_ptr<const corn_msgs::msg::ObjectPointsArray> at(std::size_t i) {
    std::lock_guard<std::mutex> lock(mutex);
    return out.at(i);
  }
};

class Sink : public cornfusion::runtime::Component {
 public:
  Sink(const ComponentContext& ctx, std::shared_ptr<Recorded> rec) : Component(ctx), rec_(std::move(rec)) {
    Qos q = Qos::reliable();
    q.depth = 1000;
    subscribe<corn_msgs::msg::ObjectPointsArray>("/fusion/object_points", q,
                                                 [this](std::shared_ptr<const corn_msgs::msg::ObjectPointsArray> m) {
                                                   std::lock_guard<std::mutex> lock(rec_->mutex);
                                                   rec_->out.push_back(std::move(m));
                                                 });
  }

 private:
  std::shared_ptr<Recorded> rec_;
};

std::vector<Eigen::Vector3f> points(const sensor_msgs::msg::PointCloud2& c) { return cc::read_xyz(c).points; }

class ScreeningComponentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void start(bool raw, bool with_tf = true) {
    ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr);
    ContainerOptions o;
    o.dds.enabled = false;
    o.diagnostics_period_s = 0.0;
    c_ = std::make_unique<Container>(o);
    rec_ = std::make_shared<Recorded>();
    c_->add_factory([this](const ComponentContext& ctx) { return std::make_unique<Sink>(ctx, rec_); },
                    ComponentOptions{"sink", "/", {}, {}, {}, {}, false});
    ComponentOptions so;
    so.name = "screening";
    so.parameters = {{"depth_cluster_tolerance_m", 0.05}};  // depth pixels 2 cm apart at 1 m with f = 100 px
    stage_ = &c_->add(kClass, so);
    if (raw) {
      ComponentOptions sy;
      sy.name = "sync";
      sync_ = &c_->add(kSync, sy);
    }
    src_ = static_cast<Source*>(&c_->add_factory(
        [raw](const ComponentContext& ctx) { return std::make_unique<Source>(ctx, raw); },
        ComponentOptions{"source", "/", {}, {}, {}, {}, false}));
    c_->start();
    if (with_tf) {
      src_->publish_tf();
      ASSERT_TRUE(Container::wait_for([&] { return count("tf_static_transforms") == 2; }, std::chrono::seconds(5)));
    }
  }
  void TearDown() override {
    if (c_) c_->shutdown(true);
  }
  uint64_t count(const std::string& name) {
    const auto c = stage_->counters();
    return c.count(name) ? c.at(name) : 0;
  }
  bool wait_out(std::size_t n) {
    return Container::wait_for([&] { return rec_->size() >= n; }, std::chrono::seconds(10));
  }

  Scene scene_;
  std::unique_ptr<Container> c_;
  std::shared_ptr<Recorded> rec_;
  cornfusion::runtime::Component* stage_ = nullptr;
  cornfusion::runtime::Component* sync_ = nullptr;
  Source* src_ = nullptr;
};

TEST_F(ScreeningComponentTest, KeepsTheLeafPointsOfBothSensors) {
  start(false);
  src_->frame(scene_, kT0 + 100'000'000);
  ASSERT_TRUE(wait_out(1));
  const auto m = rec_->at(0);
  EXPECT_EQ(cc::to_nanoseconds(m->header().stamp()), kT0 + 100'000'000);
  EXPECT_EQ(m->header().frame_id(), "camera_color_optical_frame");
  ASSERT_EQ(m->objects().size(), 1u);
  const auto& o = m->objects()[0];
  EXPECT_EQ(o.instance_id(), 7u);
  EXPECT_EQ(o.object_class(), 1u);
  const auto lidar = points(o.lidar_points());
  const auto depth = points(o.depth_points());
  ASSERT_EQ(lidar.size(), kLeafLidar);  // the 4 wall points in the contour disagree with the depth there: occluded
  ASSERT_EQ(depth.size(), kLeafDepth);
  for (const auto& p : lidar) EXPECT_NEAR(p.z(), 1.0f, 1e-5f);
  for (const auto& p : depth) EXPECT_NEAR(p.z(), 1.0f, 1e-5f);
  // LiDAR and depth describe the same square: the same extent in the camera frame.
  const auto extent = [](const std::vector<Eigen::Vector3f>& v) {
    Eigen::Vector3f lo = v.front(), hi = v.front();
    for (const auto& p : v) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    return std::make_pair(lo, hi);
  };
  const auto [llo, lhi] = extent(lidar);
  const auto [dlo, dhi] = extent(depth);
  EXPECT_LT((llo - dlo).norm(), 1e-5f);
  EXPECT_LT((lhi - dhi).norm(), 1e-5f);
  EXPECT_NEAR(llo.x(), -0.1f, 1e-5f);
  EXPECT_NEAR(lhi.y(), 0.1f, 1e-5f);
  EXPECT_EQ(count("lidar_points_occluded"), 4u);
  EXPECT_EQ(count("lidar_points_dropped_by_clustering"), 0u);
  EXPECT_EQ(count("lidar_behind_camera"), 10u);
  EXPECT_EQ(o.lidar_points().header().frame_id(), "camera_color_optical_frame");
}

TEST_F(ScreeningComponentTest, ALeafTheDepthCameraDidNotMeasureGetsNoPointsAndIsCounted) {
  start(false);
  // The leaf nearer than the near limit (no depth on it), its contour 2 px too wide on the left: the wall shows
  // in columns 68-69 (stride 2: u = 68, v = 50..70, 11 valid pixels at 3 m).
  Scene s = scene_;
  s.depth_mm(cv::Rect(70, 50, 21, 21)).setTo(0);
  src_->frame(s, kT0 + 100'000'000, [](auto&, auto&, auto&, auto& ia) {
    for (auto& p : ia.instances()[0].contours()[0].points()) p.x(p.x() < 80.0f ? 68.0f : p.x());
  });
  ASSERT_TRUE(wait_out(1));
  const auto m = rec_->at(0);
  ASSERT_EQ(m->objects().size(), 1u);
  EXPECT_EQ(m->objects()[0].instance_id(), 7u);
  EXPECT_TRUE(points(m->objects()[0].lidar_points()).empty());
  EXPECT_TRUE(points(m->objects()[0].depth_points()).empty());
  EXPECT_EQ(count("objects_depth_unmeasured"), 1u);
  EXPECT_EQ(count("depth_points_dropped_unmeasured"), 11u);
  EXPECT_EQ(count("depth_points_dropped_by_clustering"), 0u);
  EXPECT_EQ(count("lidar_points_dropped_by_clustering"), 0u);  // all counted as on depth holes
  EXPECT_EQ(count("frames_out"), 1u);
}

TEST_F(ScreeningComponentTest, BadInputsAreCountedAndTheStageGoesOn) {
  start(false);
  int64_t t = kT0;
  const auto next = [&] { return t += 100'000'000; };
  std::size_t n = 0;
  // Malformed cloud (data truncated): no LiDAR points, depth points still there.
  src_->frame(scene_, next(), [](auto& cloud, auto&, auto&, auto&) { cloud.data().resize(cloud.data().size() - 5); });
  ASSERT_TRUE(wait_out(++n));
  EXPECT_EQ(count("malformed_lidar_truncated_data"), 1u);
  EXPECT_TRUE(points(rec_->at(n - 1)->objects().at(0).lidar_points()).empty());
  EXPECT_EQ(points(rec_->at(n - 1)->objects().at(0).depth_points()).size(), kLeafDepth);
  // NaN / Inf points: dropped, counted, the rest screened.
  Scene s = scene_;
  s.lidar_points[0] = Eigen::Vector3f(std::nanf(""), 0.0f, 0.0f);
  s.lidar_points[1] = Eigen::Vector3f(0.0f, INFINITY, 0.0f);
  src_->frame(s, next());
  ASSERT_TRUE(wait_out(++n));
  EXPECT_EQ(count("lidar_non_finite"), 2u);
  EXPECT_EQ(points(rec_->at(n - 1)->objects().at(0).lidar_points()).size(), kLeafLidar - 2);
  // Zero focal length: nothing can be screened, an empty frame goes out.
  src_->frame(scene_, next(), [](auto&, auto&, auto& info, auto&) { info.k()[0] = 0.0; });
  ASSERT_TRUE(wait_out(++n));
  EXPECT_EQ(count("bad_intrinsics"), 1u);
  EXPECT_TRUE(rec_->at(n - 1)->objects().empty());
  // Depth all zero: no depth points, LiDAR points still there.
  src_->frame(scene_, next(), [](auto&, auto& depth, auto&, auto&) { std::fill(depth.data().begin(), depth.data().end(), 0); });
  ASSERT_TRUE(wait_out(++n));
  EXPECT_EQ(count("depth_no_valid_pixels"), 1u);
  EXPECT_TRUE(points(rec_->at(n - 1)->objects().at(0).depth_points()).empty());
  EXPECT_EQ(points(rec_->at(n - 1)->objects().at(0).lidar_points()).size(), kLeafLidar);
  // Depth of another size: counted, LiDAR alone.
  src_->frame(scene_, next(), [&](auto&, auto& depth, auto&, auto&) {
    depth = cc::from_mat(cv::Mat(kH / 2, kW / 2, CV_16UC1, cv::Scalar(1000)), "16UC1", depth.header());
  });
  ASSERT_TRUE(wait_out(++n));
  EXPECT_EQ(count("depth_mismatch"), 1u);
  EXPECT_EQ(points(rec_->at(n - 1)->objects().at(0).lidar_points()).size(), kLeafLidar);
  // An instance without contour: counted, its object empty.
  src_->frame(scene_, next(), [&](auto&, auto&, auto&, auto& inst) { inst = scene_.instances(t, false); });
  ASSERT_TRUE(wait_out(++n));
  EXPECT_EQ(count("instances_without_contour"), 1u);
  EXPECT_TRUE(points(rec_->at(n - 1)->objects().at(0).lidar_points()).empty());
  // Malformed instances (a box outside the image): counted, an empty frame.
  src_->frame(scene_, next(), [](auto&, auto&, auto&, auto& inst) { inst.instances()[0].box().x_offset(1000); });
  ASSERT_TRUE(wait_out(++n));
  EXPECT_EQ(count("malformed_instances_bad_field"), 1u);
  // Stamps going backwards: the parts of an older frame are late, counted, no output.
  src_->frame(scene_, t - 50'000'000);
  src_->frame(scene_, next());
  ASSERT_TRUE(wait_out(++n));
  EXPECT_EQ(count("frame_late_part"), 4u);
  EXPECT_EQ(rec_->size(), n);
  EXPECT_EQ(cc::to_nanoseconds(rec_->at(n - 1)->header().stamp()), t);
  EXPECT_EQ(count("frames_out"), n);
}

TEST_F(ScreeningComponentTest, MissingExtrinsicsLeaveTheDepthPointsOnly) {
  start(false, /*with_tf=*/false);
  src_->frame(scene_, kT0 + 100'000'000);
  ASSERT_TRUE(wait_out(1));
  EXPECT_EQ(count("extrinsics_missing"), 1u);
  const auto m = rec_->at(0);
  ASSERT_EQ(m->objects().size(), 1u);
  EXPECT_TRUE(points(m->objects()[0].lidar_points()).empty());
  EXPECT_EQ(points(m->objects()[0].depth_points()).size(), kLeafDepth);
}

TEST_F(ScreeningComponentTest, ChainFromRawSensorTopicsThroughFusionSync) {
  start(true);
  for (int i = 0; i <= 60; ++i) {
    sensor_msgs::msg::Imu m;
    m.header(header(kT0 + int64_t{i} * 5'000'000, "imu_link"));
    src_->imu.publish(std::move(m));
  }
  // Camera frames at 0, 33, 66, 100, 133 ms (parts only); a scan at 98 ms pairs with the one at 100 ms.
  for (int64_t ct : {0, 33, 66, 100, 133, 166}) {
    const int64_t t = kT0 + ct * 1'000'000;
    src_->depth.publish(cc::from_mat(scene_.depth_mm, "16UC1", header(t, "camera_color_optical_frame")));
    src_->info.publish(cc::to_camera_info(scene_.k, header(t, "camera_color_optical_frame")));
    src_->instances.publish(scene_.instances(t));
  }
  src_->lidar.publish(cc::make_xyz_cloud(header(kT0 + 98'000'000, "lidar_link"), scene_.lidar_points));
  ASSERT_TRUE(wait_out(1));
  const auto m = rec_->at(0);
  EXPECT_EQ(cc::to_nanoseconds(m->header().stamp()), kT0 + 98'000'000);
  ASSERT_EQ(m->objects().size(), 1u);
  EXPECT_EQ(points(m->objects()[0].lidar_points()).size(), kLeafLidar);
  EXPECT_EQ(points(m->objects()[0].depth_points()).size(), kLeafDepth);
}

}  // namespace
