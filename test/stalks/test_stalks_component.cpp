// The StalkClustering component (loaded by class name, container without DDS): a source publishes the rig's
// /tf_static (the camera pitched 15 deg down) and ObjectPointsArray frames of known stalks in the camera
// optical frame, a sink receives /stalks/objects. The upper and lower part of one leaning stalk (two
// instances, a leaf gap between them) come out as one stalk; two plants 30 cm apart along the row stay two
// (and merge if the up vector ignored the pitch: it comes from the extrinsics); leaves pass through
// unchanged; missing extrinsics, non-finite points and malformed clouds are counted and the stage goes on.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "corn_msgs/msg/ObjectPointsArray.h"
#include "corn_msgs/msg/StalkArray.h"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/PointCloud2.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace {

using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ComponentOptions;
using cornfusion::runtime::Container;
using cornfusion::runtime::ContainerOptions;
using cornfusion::runtime::ParamValues;
using cornfusion::runtime::Publisher;
using cornfusion::runtime::Qos;
namespace cc = cornfusion::common;

constexpr const char* kClass = "cornfusion::stalks::StalkClustering";
constexpr const char* kOptical = "camera_color_optical_frame";
constexpr int64_t kT0 = 1'000'000'000'000;
constexpr uint8_t kLeaf = 1, kStalk = 2;
const Eigen::Vector3d kCameraInBase(0.2, 0.0, 0.38);
constexpr double kPi = 3.14159265358979323846;
constexpr double kPitchRad = 15.0 * kPi / 180.0;

std_msgs::msg::Header header(int64_t t, const std::string& frame) {
  std_msgs::msg::Header h;
  h.stamp(cc::from_nanoseconds(t));
  h.frame_id(frame);
  return h;
}

/// base_link -> camera optical, the camera pitched down by `pitch`: level, z_opt = x_base, x_opt = -y_base,
/// y_opt = -z_base; then rotated about base y (positive: looking down).
Eigen::Matrix3d R_base_optical(double pitch) {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitX();
  return Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() * R;
}

/// A stalk surface in base_link: a cylinder of radius 1 cm from its foot on the ground (z = 0) along `axis`
/// (unit), 1.2 m long, rings of 12 points every 1 cm; the part with axis coordinate s in [from_m, to_m).
std::vector<Eigen::Vector3d> stalk(const Eigen::Vector3d& foot, const Eigen::Vector3d& axis, double from_m,
                                   double to_m) {
  const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
  std::vector<Eigen::Vector3d> pts;
  for (int k = 0; k < 120; ++k) {
    const double s = 0.01 * k;
    if (s < from_m || s >= to_m) continue;
    for (int j = 0; j < 12; ++j) {
      const double a = 2.0 * kPi * j / 12.0;
      pts.push_back(foot + s * axis + 0.01 * (std::cos(a) * u + std::sin(a) * v));
    }
  }
  return pts;
}

/// Leaning by `lean` from vertical towards the direction `azimuth` (in the ground plane, from base x).
Eigen::Vector3d lean_axis(double lean, double azimuth) {
  return Eigen::Vector3d(std::sin(lean) * std::cos(azimuth), std::sin(lean) * std::sin(azimuth), std::cos(lean));
}

/// base_link points in the optical frame of the camera pitched by kPitchRad.
std::vector<Eigen::Vector3f> to_optical(const std::vector<Eigen::Vector3d>& base) {
  const Eigen::Matrix3d R = R_base_optical(kPitchRad);
  std::vector<Eigen::Vector3f> out;
  for (const auto& p : base) out.push_back((R.transpose() * (p - kCameraInBase)).cast<float>());
  return out;
}

corn_msgs::msg::ObjectPoints object(uint32_t id, uint8_t cls, const std::vector<Eigen::Vector3f>& depth,
                                    const std::vector<Eigen::Vector3f>& lidar, int64_t t) {
  corn_msgs::msg::ObjectPoints o;
  o.instance_id(id);
  o.object_class(cls);
  o.depth_points(cc::make_xyz_cloud(header(t, kOptical), depth));
  o.lidar_points(cc::make_xyz_cloud(header(t, kOptical), lidar));
  return o;
}

class Source : public cornfusion::runtime::Component {
 public:
  explicit Source(const ComponentContext& ctx) : Component(ctx) {
    objects = publisher<corn_msgs::msg::ObjectPointsArray>("/fusion/object_points", Qos::reliable());
    tf = publisher<tf2_msgs::msg::TFMessage>("/tf_static", Qos::latched());
  }
  /// /tf_static with the camera pitched by `pitch` (the points are made with kPitchRad).
  void publish_tf(double pitch) {
    geometry_msgs::msg::TransformStamped m;
    m.header(header(kT0, "base_link"));
    m.child_frame_id(kOptical);
    const Eigen::Quaterniond q(R_base_optical(pitch));
    m.transform().rotation().w(q.w());
    m.transform().rotation().x(q.x());
    m.transform().rotation().y(q.y());
    m.transform().rotation().z(q.z());
    m.transform().translation().x(kCameraInBase.x());
    m.transform().translation().y(kCameraInBase.y());
    m.transform().translation().z(kCameraInBase.z());
    tf2_msgs::msg::TFMessage msg;
    msg.transforms().push_back(m);
    tf.publish(std::move(msg));
  }
  Publisher<corn_msgs::msg::ObjectPointsArray> objects;
  Publisher<tf2_msgs::msg::TFMessage> tf;
};

struct Recorded {
  std::mutex mutex;
  std::vector<std::shared_ptr<const corn_msgs::msg::ObjectPointsArray>> out;
  std::vector<std::shared_ptr<const corn_msgs::msg::StalkArray>> arrays;  ///< /stalks/clusters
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
    subscribe<corn_msgs::msg::ObjectPointsArray>("/stalks/objects", q,
                                                 [this](std::shared_ptr<const corn_msgs::msg::ObjectPointsArray> m) {
                                                   std::lock_guard<std::mutex> lock(rec_->mutex);
                                                   rec_->out.push_back(std::move(m));
                                                 });
    subscribe<corn_msgs::msg::StalkArray>("/stalks/clusters", q, [this](std::shared_ptr<const corn_msgs::msg::StalkArray> m) {
      std::lock_guard<std::mutex> lock(rec_->mutex);
      rec_->arrays.push_back(std::move(m));
    });
  }

 private:
  std::shared_ptr<Recorded> rec_;
};

std::size_t size_of(const sensor_msgs::msg::PointCloud2& c) { return cc::read_xyz(c).points.size(); }

/// Rings 1 cm apart of 12 points on a 1 cm circle: 3 cm holds the ring's neighbours on 5 rings.
ParamValues test_params() {
  return ParamValues{{"plane_eps_m", 0.03},
                     {"plane_min_points", int64_t{5}},
                     {"segment_eps_m", 0.03},
                     {"segment_min_points", int64_t{5}}};
}

class StalkClusteringTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  /// Starts source, stage and sink; with tf_pitch, publishes /tf_static and waits until the stage has it.
  void start(bool with_tf, double tf_pitch = kPitchRad, ParamValues params = test_params()) {
    ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr)
        << "libcornfusion_stalks_component.so not found in " << CORNFUSION_BINARY_DIR << "/lib/components";
    ContainerOptions o;
    o.dds.enabled = false;
    o.diagnostics_period_s = 0.0;
    c_ = std::make_unique<Container>(o);
    rec_ = std::make_shared<Recorded>();
    c_->add_factory([this](const ComponentContext& ctx) { return std::make_unique<Sink>(ctx, rec_); },
                    ComponentOptions{"sink", "/", {}, {}, {}, {}, false});
    ComponentOptions so;
    so.name = "stalks";
    so.parameters = std::move(params);
    stage_ = &c_->add(kClass, so);
    src_ =
        static_cast<Source*>(&c_->add_factory([](const ComponentContext& ctx) { return std::make_unique<Source>(ctx); },
                                              ComponentOptions{"source", "/", {}, {}, {}, {}, false}));
    c_->start();
    if (with_tf) {
      src_->publish_tf(tf_pitch);
      ASSERT_TRUE(Container::wait_for([&] { return count("tf_static_transforms") == 1; }, std::chrono::seconds(5)));
    }
  }
  void TearDown() override {
    if (c_) c_->shutdown(true);
  }
  uint64_t count(const std::string& name) {
    const auto c = stage_->counters();
    return c.count(name) ? c.at(name) : 0;
  }
  /// Publishes a frame and returns the stage's output for it.
  std::shared_ptr<const corn_msgs::msg::ObjectPointsArray> send(std::vector<corn_msgs::msg::ObjectPoints> objects) {
    corn_msgs::msg::ObjectPointsArray m;
    m.header(header(t_ += 100'000'000, kOptical));
    m.objects(std::move(objects));
    const std::size_t n = rec_->size();
    src_->objects.publish(std::move(m));
    if (!Container::wait_for([&] { return rec_->size() > n; }, std::chrono::seconds(10))) return nullptr;
    return rec_->at(n);
  }

  int64_t t_ = kT0;
  std::unique_ptr<Container> c_;
  std::shared_ptr<Recorded> rec_;
  cornfusion::runtime::Component* stage_ = nullptr;
  Source* src_ = nullptr;
};

// A stalk leaning 10 deg (forward and sideways), a leaf hiding s in [0.5, 0.65) m: lower part instance 5,
// upper part instance 3. In 3D the parts are 15 cm apart (two segments); on the ground plane the gap is
// 15 cm x sin 10 deg = 2.6 cm between ring centres, under 1 cm between the rings: one 2D cluster.
TEST_F(StalkClusteringTest, UpperAndLowerPartOfALeaningStalkAreOneStalk) {
  start(true);
  const Eigen::Vector3d foot(1.2, 0.35, 0.0), axis = lean_axis(10.0 * kPi / 180.0, kPi / 4.0);
  const auto lower = to_optical(stalk(foot, axis, 0.0, 0.5));
  const auto upper = to_optical(stalk(foot, axis, 0.65, 1.2));
  const std::vector<Eigen::Vector3f> lidar_lower(lower.begin(), lower.begin() + 7);
  const auto out =
      send({object(5, kStalk, lower, lidar_lower, t_ + 100'000'000), object(3, kStalk, upper, {}, t_ + 100'000'000)});
  ASSERT_NE(out, nullptr);
  EXPECT_EQ(cc::to_nanoseconds(out->header().stamp()), t_);
  EXPECT_EQ(out->header().frame_id(), kOptical);
  ASSERT_EQ(out->objects().size(), 1u);
  const auto& s = out->objects()[0];
  EXPECT_EQ(s.instance_id(), 3u);  // the smallest instance id of its fragments
  EXPECT_EQ(s.object_class(), kStalk);
  EXPECT_EQ(size_of(s.depth_points()), lower.size() + upper.size());
  EXPECT_EQ(size_of(s.lidar_points()), lidar_lower.size());  // carried along with its instance (points: depth)
  EXPECT_EQ(s.depth_points().header().frame_id(), kOptical);
  EXPECT_EQ(count("stalks_out"), 1u);
  EXPECT_EQ(count("stalk_fragments_merged"), 1u);
  EXPECT_EQ(count("stalk_points_dropped"), 0u);
}

// Two upright plants 30 cm apart along the row (base x), each split into two instances by a leaf. With the up
// vector from the extrinsics: two stalks. Had the up vector ignored the camera's 15 deg pitch, each stalk
// would streak 1.19 m x sin 15 deg = 31 cm along x on the "ground" plane, longer than the 30 cm x cos 15 deg =
// 29 cm between the feet there, and the two would merge (next test).
std::vector<corn_msgs::msg::ObjectPoints> two_plants(int64_t t) {
  std::vector<corn_msgs::msg::ObjectPoints> v;
  uint32_t id = 1;
  for (double x : {1.0, 1.3}) {
    const Eigen::Vector3d foot(x, 0.35, 0.0);
    v.push_back(object(id++, kStalk, to_optical(stalk(foot, Eigen::Vector3d::UnitZ(), 0.0, 0.4)), {}, t));
    v.push_back(object(id++, kStalk, to_optical(stalk(foot, Eigen::Vector3d::UnitZ(), 0.55, 1.2)), {}, t));
  }
  return v;
}

TEST_F(StalkClusteringTest, TwoPlantsThirtyCentimetresApartStayTwo) {
  start(true);
  const auto out = send(two_plants(t_ + 100'000'000));
  ASSERT_NE(out, nullptr);
  ASSERT_EQ(out->objects().size(), 2u);
  EXPECT_EQ(out->objects()[0].instance_id(), 1u);
  EXPECT_EQ(out->objects()[1].instance_id(), 3u);
  const auto in = two_plants(0);
  EXPECT_EQ(size_of(out->objects()[0].depth_points()), size_of(in[0].depth_points()) + size_of(in[1].depth_points()));
  EXPECT_EQ(size_of(out->objects()[1].depth_points()), size_of(in[2].depth_points()) + size_of(in[3].depth_points()));
  EXPECT_EQ(count("stalk_fragments_merged"), 2u);
}

TEST_F(StalkClusteringTest, UpVectorComesFromTheExtrinsics) {
  start(true, 0.0);  // the extrinsics say level: up in the optical frame is off by the real 15 deg pitch
  const auto out = send(two_plants(t_ + 100'000'000));
  ASSERT_NE(out, nullptr);
  ASSERT_EQ(out->objects().size(), 1u);
  EXPECT_EQ(out->objects()[0].instance_id(), 1u);
}

TEST_F(StalkClusteringTest, LeavesPassThroughUnchanged) {
  start(true);
  const Eigen::Vector3d foot(1.2, 0.35, 0.0);
  const auto leaf_depth = to_optical(stalk(foot + Eigen::Vector3d(0.0, -0.1, 0.6), Eigen::Vector3d::UnitX(), 0.0, 0.2));
  const std::vector<Eigen::Vector3f> leaf_lidar(leaf_depth.begin(), leaf_depth.begin() + 10);
  const auto leaf = object(9, kLeaf, leaf_depth, leaf_lidar, t_ + 100'000'000);
  const auto unknown = object(11, 0, leaf_lidar, {}, t_ + 100'000'000);
  const auto out =
      send({leaf, object(4, kStalk, to_optical(stalk(foot, Eigen::Vector3d::UnitZ(), 0.0, 1.2)), {}, t_ + 100'000'000),
            unknown});
  ASSERT_NE(out, nullptr);
  ASSERT_EQ(out->objects().size(), 3u);  // input order: leaf, stalk, unknown
  EXPECT_EQ(out->objects()[0], leaf);
  EXPECT_EQ(out->objects()[1].instance_id(), 4u);
  EXPECT_EQ(out->objects()[1].object_class(), kStalk);
  EXPECT_EQ(out->objects()[2], unknown);
  EXPECT_EQ(count("leaves_passed"), 2u);
}

TEST_F(StalkClusteringTest, MissingExtrinsicsAreCountedAndTheLeavesGoOut) {
  start(false);
  const Eigen::Vector3d foot(1.2, 0.35, 0.0);
  const auto leaf = object(9, kLeaf, to_optical(stalk(foot, Eigen::Vector3d::UnitX(), 0.0, 0.2)), {}, t_ + 100'000'000);
  const auto out = send(
      {object(4, kStalk, to_optical(stalk(foot, Eigen::Vector3d::UnitZ(), 0.0, 1.2)), {}, t_ + 100'000'000), leaf});
  ASSERT_NE(out, nullptr);
  EXPECT_EQ(count("extrinsics_missing"), 1u);
  ASSERT_EQ(out->objects().size(), 1u);
  EXPECT_EQ(out->objects()[0], leaf);
  // The extrinsics arrive: the next frame's stalk goes out.
  src_->publish_tf(kPitchRad);
  ASSERT_TRUE(Container::wait_for([&] { return count("tf_static_transforms") == 1; }, std::chrono::seconds(5)));
  const auto next =
      send({object(4, kStalk, to_optical(stalk(foot, Eigen::Vector3d::UnitZ(), 0.0, 1.2)), {}, t_ + 100'000'000)});
  ASSERT_NE(next, nullptr);
  EXPECT_EQ(next->objects().size(), 1u);
  EXPECT_EQ(count("extrinsics_missing"), 1u);
}

TEST_F(StalkClusteringTest, BadPointsAreCountedAndTheStageGoesOn) {
  start(true);
  const Eigen::Vector3d foot(1.2, 0.35, 0.0);
  // Empty frame: an empty frame goes out.
  auto out = send({});
  ASSERT_NE(out, nullptr);
  EXPECT_TRUE(out->objects().empty());
  // Non-finite points: dropped and counted, the rest clustered.
  auto pts = to_optical(stalk(foot, Eigen::Vector3d::UnitZ(), 0.0, 1.2));
  const std::size_t n = pts.size();
  pts[0].x() = std::nanf("");
  pts[1].z() = INFINITY;
  out = send({object(4, kStalk, pts, {}, t_ + 100'000'000)});
  ASSERT_NE(out, nullptr);
  EXPECT_EQ(count("non_finite_points"), 2u);
  ASSERT_EQ(out->objects().size(), 1u);
  EXPECT_EQ(size_of(out->objects()[0].depth_points()), n - 2);
  // A truncated cloud: counted, that instance has no points, the other one still clusters.
  auto bad = object(4, kStalk, to_optical(stalk(foot, Eigen::Vector3d::UnitZ(), 0.0, 1.2)), {}, t_ + 100'000'000);
  bad.depth_points().data().resize(bad.depth_points().data().size() - 5);
  out = send({bad, object(6, kStalk,
                          to_optical(stalk(foot + Eigen::Vector3d(0.0, 0.5, 0.0), Eigen::Vector3d::UnitZ(), 0.0, 1.2)),
                          {}, t_ + 100'000'000)});
  ASSERT_NE(out, nullptr);
  EXPECT_EQ(count("malformed_points_truncated_data"), 1u);
  EXPECT_EQ(count("stalk_instances_without_points"), 1u);
  ASSERT_EQ(out->objects().size(), 1u);
  EXPECT_EQ(out->objects()[0].instance_id(), 6u);
  // A stalk of scattered points only (no core point): noise, counted, no stalk.
  out = send({object(7, kStalk, {Eigen::Vector3f(0.0f, 0.0f, 1.0f), Eigen::Vector3f(0.5f, 0.0f, 1.0f)}, {},
                     t_ + 100'000'000)});
  ASSERT_NE(out, nullptr);
  EXPECT_TRUE(out->objects().empty());
  EXPECT_EQ(count("stalk_points_dropped"), 2u);
  EXPECT_EQ(count("frames_in"), 4u);
  EXPECT_EQ(count("frames_out"), 4u);
}

TEST_F(StalkClusteringTest, PointsLidarClustersTheLidarPointsAndCarriesTheDepth) {
  ParamValues p = test_params();
  p.emplace_back("points", std::string("lidar"));
  start(true, kPitchRad, p);
  const Eigen::Vector3d foot(1.2, 0.35, 0.0);
  const auto lidar = to_optical(stalk(foot, Eigen::Vector3d::UnitZ(), 0.0, 0.5));
  const auto depth = to_optical(stalk(foot, Eigen::Vector3d::UnitZ(), 0.6, 1.2));
  const auto lidar_upper = to_optical(stalk(foot, Eigen::Vector3d::UnitZ(), 0.6, 1.2));
  const auto out =
      send({object(2, kStalk, depth, lidar, t_ + 100'000'000), object(8, kStalk, {}, lidar_upper, t_ + 100'000'000)});
  ASSERT_NE(out, nullptr);
  ASSERT_EQ(out->objects().size(), 1u);
  EXPECT_EQ(out->objects()[0].instance_id(), 2u);
  EXPECT_EQ(size_of(out->objects()[0].lidar_points()), lidar.size() + lidar_upper.size());
  EXPECT_EQ(size_of(out->objects()[0].depth_points()), depth.size());
}

// /stalks/clusters: per frame the stalks with their fragments, centre and extent, the up vector used and the
// instances that had points. The same leaning stalk as above: FILL-DBSCAN makes one stalk of the two parts; plain
// DBSCAN in 3D (method dbscan_3d, the baseline) leaves them apart (15 cm gap > eps 3 cm).
TEST_F(StalkClusteringTest, StalkArrayListsFragmentsAndTheBaselineKeepsThePiecesApart) {
  const Eigen::Vector3d foot(1.2, 0.35, 0.0), axis = lean_axis(10.0 * kPi / 180.0, kPi / 4.0);
  const auto lower = to_optical(stalk(foot, axis, 0.0, 0.5));
  const auto upper = to_optical(stalk(foot, axis, 0.65, 1.2));
  for (const std::string method : {"fill_dbscan", "dbscan_3d"}) {
    SCOPED_TRACE(method);
    ParamValues p = test_params();
    p.emplace_back("method", method);
    start(true, kPitchRad, p);
    ASSERT_NE(send({object(5, kStalk, lower, {}, t_ + 100'000'000), object(3, kStalk, upper, {}, t_ + 100'000'000),
                    object(8, kStalk, {}, {}, t_ + 100'000'000)}),
              nullptr);
    ASSERT_TRUE(Container::wait_for(
        [&] {
          std::lock_guard<std::mutex> lock(rec_->mutex);
          return !rec_->arrays.empty();
        },
        std::chrono::seconds(10)));
    const auto a = rec_->arrays.front();
    EXPECT_EQ(a->method(), method);
    EXPECT_EQ(cc::to_nanoseconds(a->header().stamp()), t_);
    EXPECT_EQ(a->header().frame_id(), kOptical);
    EXPECT_EQ(a->instance_ids_in(), (std::vector<uint32_t>{3, 5}));  // 8 had no point
    const Eigen::Vector3d up_expected = R_base_optical(kPitchRad).transpose() * Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(a->up().x(), up_expected.x(), 1e-9);
    EXPECT_NEAR(a->up().y(), up_expected.y(), 1e-9);
    EXPECT_NEAR(a->up().z(), up_expected.z(), 1e-9);
    if (method == "fill_dbscan") {
      ASSERT_EQ(a->stalks().size(), 1u);
      const auto& s = a->stalks()[0];
      EXPECT_EQ(s.id(), 3u);
      EXPECT_EQ(s.fragment_ids(), (std::vector<uint32_t>{3, 5}));
      EXPECT_EQ(s.num_points(), lower.size() + upper.size());
      EXPECT_EQ(s.num_segments(), 2u);
      // The centroid of the points lies on the axis (to the ring radius' half-ring bias: full rings here, so 0)
      // at the mean height; the extent spans the two parts along up (axis length x cos 10 deg).
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const auto* part : {&lower, &upper}) {
        for (const auto& q : *part) mean += q.cast<double>();
      }
      mean /= static_cast<double>(lower.size() + upper.size());
      EXPECT_NEAR(s.centre().x(), mean.x(), 1e-5);
      EXPECT_NEAR(s.centre().y(), mean.y(), 1e-5);
      EXPECT_NEAR(s.centre().z(), mean.z(), 1e-5);
      EXPECT_NEAR(s.height_max_m() - s.height_min_m(), 1.19 * std::cos(10.0 * kPi / 180.0), 0.021);
      EXPECT_NEAR(s.diameter_m(), 0.02, 0.006);  // 2 r, plus up to slab x tan(lean) = 3.5 mm
    } else {
      ASSERT_EQ(a->stalks().size(), 2u);
      std::vector<std::vector<uint32_t>> fragments{a->stalks()[0].fragment_ids(), a->stalks()[1].fragment_ids()};
      std::sort(fragments.begin(), fragments.end());
      EXPECT_EQ(fragments, (std::vector<std::vector<uint32_t>>{{3}, {5}}));
      EXPECT_EQ(a->stalks()[0].num_segments(), 1u);
    }
    c_->shutdown(true);
    c_.reset();
  }
}

TEST_F(StalkClusteringTest, RejectsBadParameters) {
  ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr);
  ContainerOptions o;
  o.dds.enabled = false;
  o.diagnostics_period_s = 0.0;
  Container c(o);
  for (const auto& [name, value] : ParamValues{{"points", std::string("sideways")},
                                               {"method", std::string("kmeans")},
                                               {"up_source", std::string("imu")},
                                               {"plane_eps_m", 0.0},
                                               {"segment_min_points", int64_t{0}},
                                               {"plane_eps_m", std::nan("")}}) {
    ComponentOptions so;
    so.name = "stalks";
    so.parameters = {{name, value}};
    EXPECT_THROW(c.add(kClass, so), std::exception) << name;
  }
}

}  // namespace
