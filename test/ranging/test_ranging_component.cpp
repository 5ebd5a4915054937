// The ObjectRanging component (loaded by class name, container without DDS): a test source publishes the
// rig's /tf_static and ObjectPointsArrays of a known leaf and stalk in the camera optical frame; the
// CornFeatures must carry what range_object() gives on the same points moved into base_link (computed here),
// for each mode; bad input (no extrinsics, NaN points, few points, empty or malformed objects) is counted and
// handled by the component's written rules.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "corn_msgs/msg/CornFeatures.h"
#include "corn_msgs/msg/MotionEstimate.h"
#include "corn_msgs/msg/StalkTracks.h"
#include "corn_msgs/msg/ObjectPointsArray.h"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/ranging/object_range.hpp"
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
namespace cr = cornfusion::ranging;
namespace flags = corn_msgs::msg::CornFeature_Constants;

constexpr const char* kClass = "cornfusion::ranging::ObjectRanging";
constexpr const char* kOptical = "camera_color_optical_frame";
constexpr int64_t kT0 = 1'000'000'000'000;
const Eigen::Vector3d kCameraInBase(0.2, 0.0, 0.38), kLidarInBase(0.1, 0.0, 0.46);
// Points are float32 on the wire; the transform's rotation goes through a quaternion: both sides compute in
// double from the same floats, so they differ by rounding only (1e-15 m at 1 m); 1e-12 m leaves margin.
constexpr double kTol = 1e-12;

std_msgs::msg::Header header(int64_t t, const std::string& frame) {
  std_msgs::msg::Header h;
  h.stamp(cc::from_nanoseconds(t));
  h.frame_id(frame);
  return h;
}

/// base_link -> camera optical: z_opt = x_base, x_opt = -y_base, y_opt = -z_base.
Eigen::Isometry3d T_base_optical() {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = kCameraInBase;
  return T;
}

geometry_msgs::msg::TransformStamped transform(const std::string& child, const Eigen::Isometry3d& T) {
  geometry_msgs::msg::TransformStamped m;
  m.header(header(kT0, "base_link"));
  m.child_frame_id(child);
  const Eigen::Quaterniond q(T.linear());
  m.transform().rotation().w(q.w());
  m.transform().rotation().x(q.x());
  m.transform().rotation().y(q.y());
  m.transform().rotation().z(q.z());
  m.transform().translation().x(T.translation().x());
  m.transform().translation().y(T.translation().y());
  m.transform().translation().z(T.translation().z());
  return m;
}

using Cloud = std::vector<Eigen::Vector3f>;

/// One object's points in the camera optical frame (seeded): a leaf patch about 1 m ahead (LiDAR: 4 rings of
/// 10 points; depth: a 12 x 12 grid), a stalk 1.3 m ahead, 0.25 m to the right (LiDAR: one column of 8 points
/// with a little spread; depth: 3 x 20).
struct Object {
  uint32_t id = 0;
  uint8_t object_class = 1;
  Cloud lidar, depth;
};

Cloud patch(std::mt19937& rng, int nu, int nv, double x0, double x1, double y0, double y1, double z, double noise) {
  std::normal_distribution<double> n(0.0, noise);
  Cloud c;
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      const double x = x0 + (x1 - x0) * i / (nu - 1) + n(rng);
      const double y = y0 + (y1 - y0) * j / (nv - 1) + n(rng);
      const double zz = z + 0.5 * x * x + 0.1 * y + n(rng);  // curled, tilted
      c.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(zz));
    }
  }
  return c;
}

Object leaf(uint32_t seed) {
  std::mt19937 rng(seed);
  Object o;
  o.id = 3;
  o.object_class = 1;
  o.lidar = patch(rng, 10, 4, -0.1, 0.1, -0.08, 0.08, 1.0, 0.004);
  o.depth = patch(rng, 12, 12, -0.1, 0.1, -0.1, 0.1, 1.01, 0.002);
  return o;
}

Object stalk(uint32_t seed) {
  std::mt19937 rng(seed);
  Object o;
  o.id = 5;
  o.object_class = 2;
  o.lidar = patch(rng, 2, 8, 0.245, 0.255, -0.3, 0.2, 1.3, 0.003);
  o.depth = patch(rng, 3, 20, 0.24, 0.26, -0.3, 0.3, 1.29, 0.001);
  return o;
}

class Source : public cornfusion::runtime::Component {
 public:
  explicit Source(const ComponentContext& ctx) : Component(ctx) {
    objects = publisher<corn_msgs::msg::ObjectPointsArray>("/fusion/object_points", Qos::reliable());
    tf = publisher<tf2_msgs::msg::TFMessage>("/tf_static", Qos::latched());
    weights = publisher<corn_msgs::msg::MotionEstimate>("/fusion/motion", Qos::reliable());
    tracks = publisher<corn_msgs::msg::StalkTracks>("/stalks/tracks", Qos::reliable());
  }
  /// A StalkTracking-like message at t: per (track id, this frame's stalk id; 0 = not seen now).
  static corn_msgs::msg::StalkTracks track_list(int64_t t, const std::vector<std::pair<uint32_t, uint32_t>>& ids) {
    corn_msgs::msg::StalkTracks m;
    m.header(header(t, "base_link"));
    for (const auto& [track, stalk] : ids) {
      corn_msgs::msg::StalkTrack k;
      k.track_id(track);
      k.stalk_id(stalk);
      m.tracks().push_back(k);
    }
    return m;
  }
  /// A MotionFusion-like estimate at t: per (id, LiDAR weight, case).
  static corn_msgs::msg::MotionEstimate estimate(int64_t t, const std::vector<std::tuple<uint32_t, double, uint8_t>>& w) {
    corn_msgs::msg::MotionEstimate m;
    m.header(header(t, kOptical));
    for (const auto& [id, lw, c] : w) {
      corn_msgs::msg::ObjectWeight o;
      o.instance_id(id);
      o.lidar_weight(lw);
      o.depth_weight(1.0 - lw);
      o.fusion_case(c);
      m.objects().push_back(o);
    }
    return m;
  }
  void publish_tf() {
    tf2_msgs::msg::TFMessage m;
    Eigen::Isometry3d T_lidar = Eigen::Isometry3d::Identity();
    T_lidar.translation() = kLidarInBase;
    m.transforms().push_back(transform("lidar_link", T_lidar));
    m.transforms().push_back(transform(kOptical, T_base_optical()));
    tf.publish(std::move(m));
  }
  static corn_msgs::msg::ObjectPointsArray array(int64_t t, const std::vector<Object>& objs) {
    corn_msgs::msg::ObjectPointsArray m;
    m.header(header(t, kOptical));
    for (const Object& o : objs) {
      corn_msgs::msg::ObjectPoints p;
      p.instance_id(o.id);
      p.object_class(o.object_class);
      p.lidar_points(cc::make_xyz_cloud(m.header(), o.lidar));
      p.depth_points(cc::make_xyz_cloud(m.header(), o.depth));
      m.objects().push_back(std::move(p));
    }
    return m;
  }
  Publisher<corn_msgs::msg::ObjectPointsArray> objects;
  Publisher<tf2_msgs::msg::TFMessage> tf;
  Publisher<corn_msgs::msg::MotionEstimate> weights;
  Publisher<corn_msgs::msg::StalkTracks> tracks;
};

struct Recorded {
  std::mutex mutex;
  std::vector<std::shared_ptr<const corn_msgs::msg::CornFeatures>> out;
  std::size_t size() {
    std::lock_guard<std::mutex> lock(mutex);
    return out.size();
  }
  std::shared_ptr<const corn_msgs::msg::CornFeatures> at(std::size_t i) {
    std::lock_guard<std::mutex> lock(mutex);
    return out.at(i);
  }
};

class Sink : public cornfusion::runtime::Component {
 public:
  Sink(const ComponentContext& ctx, std::shared_ptr<Recorded> rec) : Component(ctx), rec_(std::move(rec)) {
    Qos q = Qos::reliable();
    q.depth = 1000;
    subscribe<corn_msgs::msg::CornFeatures>("/corn/features", q,
                                            [this](std::shared_ptr<const corn_msgs::msg::CornFeatures> m) {
                                              std::lock_guard<std::mutex> lock(rec_->mutex);
                                              rec_->out.push_back(std::move(m));
                                            });
  }

 private:
  std::shared_ptr<Recorded> rec_;
};

/// The points in base_link, finite ones only, as the component must see them.
std::vector<Eigen::Vector3d> in_base(const Cloud& c) {
  std::vector<Eigen::Vector3d> v;
  for (const auto& p : c) {
    if (p.allFinite()) v.push_back(T_base_optical() * p.cast<double>());
  }
  return v;
}

cr::RangingOptions options(const Eigen::Vector3d& origin = kCameraInBase) {
  cr::RangingOptions o;
  o.alpha_radius_m = 0.05;
  o.origin_base_link_m = origin;
  return o;
}

Eigen::Vector3d vec(const geometry_msgs::msg::Point& p) { return {p.x(), p.y(), p.z()}; }

/// Hull and extremes of a feature against range_object() of `pts`.
void expect_hull(const corn_msgs::msg::CornFeature& f, const std::vector<Eigen::Vector3d>& pts,
                 const cr::RangingOptions& o) {
  const cr::ObjectRange r = cr::range_object(pts, o);
  const auto& h = f.hull();
  EXPECT_LT((vec(h.left()) - r.left.point_base_link_m).norm(), kTol);
  EXPECT_LT((vec(h.right()) - r.right.point_base_link_m).norm(), kTol);
  EXPECT_LT((vec(h.top()) - r.top.point_base_link_m).norm(), kTol);
  EXPECT_LT((vec(h.bottom()) - r.bottom.point_base_link_m).norm(), kTol);
  EXPECT_NEAR(h.left_distance_m(), r.left.depth_m, kTol);
  EXPECT_NEAR(h.right_distance_m(), r.right.depth_m, kTol);
  EXPECT_NEAR(h.top_distance_m(), r.top.depth_m, kTol);
  EXPECT_NEAR(h.bottom_distance_m(), r.bottom.depth_m, kTol);
  EXPECT_EQ(h.alpha(), o.alpha_radius_m);
  const auto ring = cr::largest_outer_ring_plane_m(r);
  ASSERT_EQ(h.hull().size(), ring.size());
  for (std::size_t i = 0; i < ring.size(); ++i) {
    EXPECT_EQ(h.hull()[i].x(), static_cast<float>(ring[i].x())) << i;
    EXPECT_EQ(h.hull()[i].y(), static_cast<float>(ring[i].y())) << i;
  }
}

/// Distances, centroid and hull of a single-sensor feature against range_object() of `pts`.
void expect_single(const corn_msgs::msg::CornFeature& f, const std::vector<Eigen::Vector3d>& pts,
                   const cr::RangingOptions& o) {
  const cr::ObjectRange r = cr::range_object(pts, o);
  EXPECT_NEAR(f.mean_distance_m(), r.mean_forward_distance_m, kTol);
  EXPECT_LT((vec(f.centroid()) - r.centroid_base_link_m).norm(), kTol);
  EXPECT_NEAR(f.range_m(), r.range_m, kTol);
  EXPECT_NEAR(f.lateral_m(), r.lateral_m, kTol);
  expect_hull(f, pts, o);
}

class RangingComponentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void start(ParamValues params, bool with_tf = true) {
    ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr)
        << "libcornfusion_ranging_component.so not found in " << CORNFUSION_BINARY_DIR << "/lib/components";
    ContainerOptions o;
    o.dds.enabled = false;
    o.diagnostics_period_s = 0.0;
    c_ = std::make_unique<Container>(o);
    rec_ = std::make_shared<Recorded>();
    c_->add_factory([this](const ComponentContext& ctx) { return std::make_unique<Sink>(ctx, rec_); },
                    ComponentOptions{"sink", "/", {}, {}, {}, {}, false});
    ComponentOptions so;
    so.name = "ranging";
    so.parameters = std::move(params);
    stage_ = &c_->add(kClass, so);
    src_ = static_cast<Source*>(&c_->add_factory([](const ComponentContext& ctx) { return std::make_unique<Source>(ctx); },
                                                 ComponentOptions{"source", "/", {}, {}, {}, {}, false}));
    c_->start();
    if (with_tf) publish_tf();
  }
  void publish_tf() {
    const uint64_t before = count("tf_static_transforms");
    src_->publish_tf();
    ASSERT_TRUE(Container::wait_for([&] { return count("tf_static_transforms") == before + 2; }, std::chrono::seconds(5)));
  }
  void TearDown() override {
    if (c_) c_->shutdown(true);
  }
  uint64_t count(const std::string& name) {
    const auto c = stage_->counters();
    return c.count(name) ? c.at(name) : 0;
  }
  /// Publishes one frame and waits for the stage to have taken it; the features, or null when none came.
  std::shared_ptr<const corn_msgs::msg::CornFeatures> send(const corn_msgs::msg::ObjectPointsArray& m) {
    const uint64_t done = count("frames_out") + count("frames_dropped");
    const std::size_t out = rec_->size();
    src_->objects.publish(corn_msgs::msg::ObjectPointsArray(m));
    EXPECT_TRUE(Container::wait_for([&] { return count("frames_out") + count("frames_dropped") == done + 1; },
                                    std::chrono::seconds(10)));
    if (count("frames_out") == out) return nullptr;  // the stage dropped it
    EXPECT_TRUE(Container::wait_for([&] { return rec_->size() == out + 1; }, std::chrono::seconds(10)));
    return rec_->size() > out ? rec_->at(out) : nullptr;
  }

  std::unique_ptr<Container> c_;
  std::shared_ptr<Recorded> rec_;
  cornfusion::runtime::Component* stage_ = nullptr;
  Source* src_ = nullptr;
};

TEST_F(RangingComponentTest, FusedModeWeighsTheSensorsPerObjectAndTakesTheHullOfTheUnion) {
  const double w = 0.3;
  start({{"lidar_weight", w}});
  const Object l = leaf(1), s = stalk(2);
  const auto m = send(Source::array(kT0 + 100'000'000, {l, s}));
  ASSERT_TRUE(m);
  EXPECT_EQ(cc::to_nanoseconds(m->header().stamp()), kT0 + 100'000'000);
  EXPECT_EQ(m->header().frame_id(), "base_link");
  ASSERT_EQ(m->leaves().size(), 1u);
  ASSERT_EQ(m->stalks().size(), 1u);
  const auto o = options();
  for (const auto& [f, obj] : {std::make_pair(m->leaves()[0], l), std::make_pair(m->stalks()[0], s)}) {
    SCOPED_TRACE(obj.id);
    EXPECT_EQ(f.id(), obj.id);
    EXPECT_EQ(f.object_class(), obj.object_class);
    const auto L = in_base(obj.lidar), D = in_base(obj.depth);
    const auto rl = cr::range_object(L, o), rd = cr::range_object(D, o);
    EXPECT_NEAR(f.mean_distance_m(), w * rl.mean_forward_distance_m + (1 - w) * rd.mean_forward_distance_m, kTol);
    const Eigen::Vector3d c = w * rl.centroid_base_link_m + (1 - w) * rd.centroid_base_link_m;
    EXPECT_LT((vec(f.centroid()) - c).norm(), kTol);
    EXPECT_NEAR(f.range_m(), (c - kCameraInBase).norm(), kTol);
    EXPECT_NEAR(f.lateral_m(), c.y() - kCameraInBase.y(), kTol);
    auto all = L;
    all.insert(all.end(), D.begin(), D.end());
    expect_hull(f, all, o);
    EXPECT_GE(f.hull().hull().size(), 3u);
    EXPECT_EQ(f.lidar_points(), obj.lidar.size());
    EXPECT_EQ(f.depth_points(), obj.depth.size());
    EXPECT_EQ(f.lidar_weight(), w);
    EXPECT_EQ(f.flags(), 0u);
    EXPECT_EQ(f.confidence(), 1.0);
  }
  // The leaf 1 m ahead of the camera, the stalk 1.3 m ahead and 0.25 m to its right (optical x = -y_base).
  EXPECT_NEAR(m->leaves()[0].mean_distance_m(), 1.0, 0.03);
  EXPECT_NEAR(m->stalks()[0].mean_distance_m(), 1.3 + 0.5 * 0.25 * 0.25, 0.03);
  EXPECT_NEAR(m->stalks()[0].lateral_m(), -0.25, 0.01);
  EXPECT_EQ(count("leaves"), 1u);
  EXPECT_EQ(count("stalks"), 1u);
  EXPECT_EQ(count("frames_out"), 1u);
}

struct SingleMode {
  const char* mode;
  bool lidar;
};

class RangingModeTest : public RangingComponentTest, public ::testing::WithParamInterface<SingleMode> {};

TEST_P(RangingModeTest, SingleSensorModeRangesOnlyItsPoints) {
  const SingleMode p = GetParam();
  start({{"mode", std::string(p.mode)}});
  const Object l = leaf(3), s = stalk(4);
  const auto m = send(Source::array(kT0, {l, s}));
  ASSERT_TRUE(m);
  ASSERT_EQ(m->leaves().size(), 1u);
  ASSERT_EQ(m->stalks().size(), 1u);
  for (const auto& [f, obj] : {std::make_pair(m->leaves()[0], l), std::make_pair(m->stalks()[0], s)}) {
    SCOPED_TRACE(obj.id);
    expect_single(f, in_base(p.lidar ? obj.lidar : obj.depth), options());
    EXPECT_GE(f.hull().hull().size(), 3u);
    EXPECT_EQ(f.lidar_points(), p.lidar ? obj.lidar.size() : 0u);
    EXPECT_EQ(f.depth_points(), p.lidar ? 0u : obj.depth.size());
    EXPECT_EQ(f.lidar_weight(), p.lidar ? 1.0 : 0.0);
    EXPECT_EQ(f.flags(), p.lidar ? flags::FLAG_LIDAR_ONLY : flags::FLAG_DEPTH_ONLY);
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, RangingModeTest, ::testing::Values(SingleMode{"lidar", true}, SingleMode{"depth", false}),
                         [](const ::testing::TestParamInfo<SingleMode>& i) { return std::string(i.param.mode); });

TEST_F(RangingComponentTest, FusedModeTakesThePerObjectWeightsOfTheFramesEstimate) {
  start({{"weights_topic", std::string("/fusion/motion")}, {"lidar_weight", 0.5}});
  namespace ow = corn_msgs::msg::ObjectWeight_Constants;
  const Object l = leaf(1), s = stalk(2);
  const auto o = options();
  const auto fused = [&](const Object& obj, double w) {
    const auto rl = cr::range_object(in_base(obj.lidar), o), rd = cr::range_object(in_base(obj.depth), o);
    return w * rl.mean_forward_distance_m + (1 - w) * rd.mean_forward_distance_m;
  };
  // Points first, then the estimate: the frame waits for it. The stalk has no weight (CASE_NONE): fixed, flagged.
  const int64_t t1 = kT0 + 100'000'000;
  src_->objects.publish(Source::array(t1, {l, s}));
  ASSERT_TRUE(Container::wait_for([&] { return count("frames_in") == 1; }, std::chrono::seconds(5)));
  EXPECT_EQ(count("frames_out"), 0u);
  src_->weights.publish(Source::estimate(t1, {{l.id, 0.8, ow::CASE_BOTH}, {s.id, 0.0, ow::CASE_NONE}}));
  ASSERT_TRUE(Container::wait_for([&] { return rec_->size() == 1; }, std::chrono::seconds(5)));
  auto m = rec_->at(0);
  ASSERT_EQ(m->leaves().size(), 1u);
  ASSERT_EQ(m->stalks().size(), 1u);
  EXPECT_EQ(m->leaves()[0].lidar_weight(), 0.8);
  EXPECT_NEAR(m->leaves()[0].mean_distance_m(), fused(l, 0.8), kTol);
  EXPECT_EQ(m->leaves()[0].flags(), 0u);
  EXPECT_EQ(m->stalks()[0].lidar_weight(), 0.5);
  EXPECT_NEAR(m->stalks()[0].mean_distance_m(), fused(s, 0.5), kTol);
  EXPECT_EQ(m->stalks()[0].flags(), flags::FLAG_FIXED_WEIGHT);
  EXPECT_EQ(count("objects_fixed_weight"), 1u);
  // The estimate first, then the points: matched on arrival.
  const int64_t t2 = kT0 + 200'000'000;
  src_->weights.publish(Source::estimate(t2, {{l.id, 0.25, ow::CASE_BOTH}, {s.id, 1.0, ow::CASE_LIDAR_ONLY}}));
  src_->objects.publish(Source::array(t2, {l, s}));
  ASSERT_TRUE(Container::wait_for([&] { return rec_->size() == 2; }, std::chrono::seconds(5)));
  m = rec_->at(1);
  EXPECT_EQ(cc::to_nanoseconds(m->header().stamp()), t2);
  EXPECT_NEAR(m->leaves()[0].mean_distance_m(), fused(l, 0.25), kTol);
  EXPECT_NEAR(m->stalks()[0].mean_distance_m(), fused(s, 1.0), kTol);
  EXPECT_EQ(count("weights_missing"), 0u);
}

TEST_F(RangingComponentTest, FramesWhoseEstimateDoesNotComeGoOutWithTheFixedWeight) {
  start({{"weights_topic", std::string("/fusion/motion")}, {"lidar_weight", 0.3}, {"max_pending_frames", int64_t{2}}});
  const Object l = leaf(1);
  for (int i = 1; i <= 3; ++i) src_->objects.publish(Source::array(kT0 + i * 100'000'000, {l}));
  // The third frame pushes the first out, with the fixed weight and flagged.
  ASSERT_TRUE(Container::wait_for([&] { return rec_->size() == 1; }, std::chrono::seconds(5)));
  const auto m = rec_->at(0);
  EXPECT_EQ(cc::to_nanoseconds(m->header().stamp()), kT0 + 100'000'000);
  ASSERT_EQ(m->leaves().size(), 1u);
  EXPECT_EQ(m->leaves()[0].lidar_weight(), 0.3);
  EXPECT_EQ(m->leaves()[0].flags(), flags::FLAG_FIXED_WEIGHT);
  EXPECT_EQ(count("weights_missing"), 1u);
  // An estimate for a frame that already went out is dropped once max_pending_frames newer ones wait.
  for (int i = 0; i < 3; ++i) src_->weights.publish(Source::estimate(kT0 + (10 + i) * 100'000'000, {}));
  ASSERT_TRUE(Container::wait_for([&] { return count("weights_unmatched") == 1; }, std::chrono::seconds(5)));
  EXPECT_EQ(rec_->size(), 1u);
}

TEST_F(RangingComponentTest, StalksTakeTheirStableIdFromTheTracksOfTheSameStamp) {
  start({{"weights_topic", std::string("/fusion/motion")}, {"tracks_topic", std::string("/stalks/tracks")},
         {"max_pending_frames", int64_t{2}}});
  namespace ow = corn_msgs::msg::ObjectWeight_Constants;
  const Object l = leaf(1), s = stalk(2);
  // Points, then tracks, then the estimate: the frame waits for both side inputs.
  const int64_t t1 = kT0 + 100'000'000;
  src_->objects.publish(Source::array(t1, {l, s}));
  src_->tracks.publish(Source::track_list(t1, {{7, s.id}, {4, 0}}));  // track 4 is not seen in this frame
  ASSERT_TRUE(Container::wait_for([&] { return count("frames_in") == 1; }, std::chrono::seconds(5)));
  EXPECT_EQ(rec_->size(), 0u);
  src_->weights.publish(Source::estimate(t1, {{l.id, 0.5, ow::CASE_BOTH}, {s.id, 0.5, ow::CASE_BOTH}}));
  ASSERT_TRUE(Container::wait_for([&] { return rec_->size() == 1; }, std::chrono::seconds(5)));
  auto m = rec_->at(0);
  ASSERT_EQ(m->stalks().size(), 1u);
  EXPECT_EQ(m->stalks()[0].id(), s.id);
  EXPECT_EQ(m->stalks()[0].track_id(), 7u);
  ASSERT_EQ(m->leaves().size(), 1u);
  EXPECT_EQ(m->leaves()[0].track_id(), 0u);  // leaves are not tracked
  // Tracks that claim no stalk of the frame: track_id 0, counted.
  const int64_t t2 = kT0 + 200'000'000;
  src_->weights.publish(Source::estimate(t2, {}));
  src_->tracks.publish(Source::track_list(t2, {{7, 0}}));
  src_->objects.publish(Source::array(t2, {s}));
  ASSERT_TRUE(Container::wait_for([&] { return rec_->size() == 2; }, std::chrono::seconds(5)));
  EXPECT_EQ(rec_->at(1)->stalks().at(0).track_id(), 0u);
  EXPECT_EQ(count("stalks_untracked"), 1u);
  // Tracks that never come: the frame is pushed out by newer ones with track_id 0 (tracks_missing), weights kept.
  for (int i = 3; i <= 5; ++i) {
    const int64_t t = kT0 + i * 100'000'000;
    src_->weights.publish(Source::estimate(t, {{s.id, 0.9, ow::CASE_BOTH}}));
    src_->objects.publish(Source::array(t, {s}));
  }
  ASSERT_TRUE(Container::wait_for([&] { return rec_->size() == 3; }, std::chrono::seconds(5)));
  m = rec_->at(2);
  EXPECT_EQ(cc::to_nanoseconds(m->header().stamp()), kT0 + 300'000'000);
  EXPECT_EQ(m->stalks().at(0).track_id(), 0u);
  EXPECT_EQ(m->stalks().at(0).lidar_weight(), 0.9);
  EXPECT_EQ(count("tracks_missing"), 1u);
  EXPECT_EQ(count("weights_missing"), 0u);
}

TEST_F(RangingComponentTest, ViewingOriginBaseLinkMeasuresFromBaseLink) {
  start({{"mode", std::string("depth")}, {"viewing_origin", std::string("base_link")}});
  const Object l = leaf(5);
  const auto m = send(Source::array(kT0, {l}));
  ASSERT_TRUE(m);
  ASSERT_EQ(m->leaves().size(), 1u);
  expect_single(m->leaves()[0], in_base(l.depth), options(Eigen::Vector3d::Zero()));
  EXPECT_NEAR(m->leaves()[0].mean_distance_m(), 1.2, 0.03);  // camera 0.2 m ahead of base_link
}

TEST_F(RangingComponentTest, MissingExtrinsicsAreCountedAndNothingIsPublished) {
  start({}, /*with_tf=*/false);
  const auto frame = Source::array(kT0, {leaf(6)});
  EXPECT_FALSE(send(frame));
  EXPECT_EQ(count("extrinsics_missing"), 1u);
  EXPECT_EQ(count("frames_out"), 0u);
  EXPECT_EQ(rec_->size(), 0u);
  // Once /tf_static arrives the same frame is ranged.
  publish_tf();
  const auto m = send(frame);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->leaves().size(), 1u);
  EXPECT_EQ(count("extrinsics_missing"), 1u);
}

TEST_F(RangingComponentTest, ABadTransformIsCountedAndIgnored) {
  start({}, /*with_tf=*/false);
  tf2_msgs::msg::TFMessage bad;
  bad.transforms().push_back(transform(kOptical, T_base_optical()));
  bad.transforms()[0].transform().rotation().w(0.0);
  bad.transforms()[0].transform().rotation().x(0.0);
  bad.transforms()[0].transform().rotation().y(0.0);
  bad.transforms()[0].transform().rotation().z(0.0);
  src_->tf.publish(std::move(bad));
  ASSERT_TRUE(Container::wait_for([&] { return count("bad_transform") == 1; }, std::chrono::seconds(5)));
  EXPECT_FALSE(send(Source::array(kT0, {leaf(6)})));
  EXPECT_EQ(count("extrinsics_missing"), 1u);
}

TEST_F(RangingComponentTest, NonFinitePointsAreDroppedAndCounted) {
  start({});
  Object l = leaf(7);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  l.lidar[0].x() = nan;
  l.lidar[5].z() = inf;
  l.depth[2].y() = nan;
  const auto m = send(Source::array(kT0, {l}));
  ASSERT_TRUE(m);
  ASSERT_EQ(m->leaves().size(), 1u);
  EXPECT_EQ(count("lidar_non_finite"), 2u);
  EXPECT_EQ(count("depth_non_finite"), 1u);
  const auto& f = m->leaves()[0];
  EXPECT_EQ(f.lidar_points(), l.lidar.size() - 2);
  EXPECT_EQ(f.depth_points(), l.depth.size() - 1);
  const auto L = in_base(l.lidar), D = in_base(l.depth);
  const auto o = options();
  const double w = 0.5;
  EXPECT_NEAR(f.mean_distance_m(),
              w * cr::range_object(L, o).mean_forward_distance_m + (1 - w) * cr::range_object(D, o).mean_forward_distance_m,
              kTol);
  EXPECT_TRUE(std::isfinite(f.range_m()));
  EXPECT_EQ(f.flags(), 0u);
}

TEST_F(RangingComponentTest, FewPointsAreFlaggedAndASparseSensorIsLeftOutOfTheFusion) {
  start({{"min_points", int64_t{10}}});
  Object sparse_lidar = leaf(8);
  sparse_lidar.lidar.resize(4);  // < 10: the depth alone
  Object both_sparse = stalk(9);
  both_sparse.id = 6;
  both_sparse.lidar.resize(3);
  both_sparse.depth.resize(5);  // neither has 10: both fused, flagged
  const auto m = send(Source::array(kT0, {sparse_lidar, both_sparse}));
  ASSERT_TRUE(m);
  ASSERT_EQ(m->leaves().size(), 1u);
  ASSERT_EQ(m->stalks().size(), 1u);
  const auto& a = m->leaves()[0];
  EXPECT_EQ(a.flags(), flags::FLAG_DEPTH_ONLY);
  EXPECT_EQ(a.lidar_weight(), 0.0);
  EXPECT_EQ(a.lidar_points(), 0u);
  expect_single(a, in_base(sparse_lidar.depth), options());
  const auto& b = m->stalks()[0];
  EXPECT_EQ(b.flags(), flags::FLAG_FEW_POINTS);
  EXPECT_EQ(b.lidar_weight(), 0.5);
  EXPECT_EQ(b.lidar_points(), 3u);
  EXPECT_EQ(b.depth_points(), 5u);
  EXPECT_NEAR(b.confidence(), 8.0 / 10.0, 1e-15);
  EXPECT_EQ(count("objects_few_points"), 1u);
}

TEST_F(RangingComponentTest, FewPointsInASingleSensorModeAreFlagged) {
  start({{"mode", std::string("lidar")}, {"min_points", int64_t{10}}});
  Object l = leaf(10);
  l.lidar.resize(4);
  const auto m = send(Source::array(kT0, {l}));
  ASSERT_TRUE(m);
  ASSERT_EQ(m->leaves().size(), 1u);
  const auto& f = m->leaves()[0];
  EXPECT_EQ(f.flags(), flags::FLAG_LIDAR_ONLY | flags::FLAG_FEW_POINTS);
  expect_single(f, in_base(l.lidar), options());  // 4 points nearly on a line: no hull polygon, extremes from all
  EXPECT_EQ(count("objects_few_points"), 1u);
}

TEST_F(RangingComponentTest, EmptyUnknownAndMalformedObjectsFollowTheRules) {
  start({{"mode", std::string("lidar")}});
  // An empty frame: an empty CornFeatures goes out (nothing seen is news too).
  const auto empty = send(Source::array(kT0, {}));
  ASSERT_TRUE(empty);
  EXPECT_TRUE(empty->leaves().empty());
  EXPECT_TRUE(empty->stalks().empty());
  // No LiDAR point (depth points only, in lidar mode), unknown class, a malformed cloud: not published.
  Object no_points = leaf(11);
  no_points.lidar.clear();
  Object unknown = leaf(12);
  unknown.id = 9;
  unknown.object_class = 0;
  const Object good = stalk(13);
  auto frame = Source::array(kT0 + 1, {no_points, unknown, leaf(14), good});
  frame.objects()[2].lidar_points().data().resize(7);  // truncated
  const auto m = send(frame);
  ASSERT_TRUE(m);
  EXPECT_TRUE(m->leaves().empty());
  ASSERT_EQ(m->stalks().size(), 1u);
  EXPECT_EQ(m->stalks()[0].id(), good.id);
  EXPECT_EQ(count("objects_without_points"), 2u);  // the empty one and the malformed one
  EXPECT_EQ(count("objects_unknown_class"), 1u);
  EXPECT_EQ(count("malformed_lidar_truncated_data"), 1u);
  EXPECT_EQ(count("frames_out"), 2u);
}

TEST_F(RangingComponentTest, ACloudInAnotherFrameUsesItsOwnExtrinsics) {
  start({{"mode", std::string("lidar")}});
  const Object l = leaf(15);
  auto frame = Source::array(kT0, {l});
  // The same points expressed in lidar_link (a translation from base_link).
  Cloud in_lidar;
  for (const auto& p : l.lidar) {
    in_lidar.push_back((T_base_optical() * p.cast<double>() - kLidarInBase).cast<float>());
  }
  frame.objects()[0].lidar_points(cc::make_xyz_cloud(header(kT0, "lidar_link"), in_lidar));
  const auto m = send(frame);
  ASSERT_TRUE(m);
  ASSERT_EQ(m->leaves().size(), 1u);
  std::vector<Eigen::Vector3d> expected;
  for (const auto& p : in_lidar) expected.push_back(p.cast<double>() + kLidarInBase);
  expect_single(m->leaves()[0], expected, options());
  // A frame without extrinsics: that sensor's points are not used.
  frame.objects()[0].lidar_points(cc::make_xyz_cloud(header(kT0, "nowhere"), in_lidar));
  const auto n = send(frame);
  ASSERT_TRUE(n);
  EXPECT_TRUE(n->leaves().empty());
  EXPECT_EQ(count("extrinsics_missing"), 1u);
  EXPECT_EQ(count("objects_without_points"), 1u);
}

TEST_F(RangingComponentTest, InvalidParametersAreRejectedAtConstruction) {
  ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr);  // else add() throws anyway
  ContainerOptions o;
  o.dds.enabled = false;
  o.diagnostics_period_s = 0.0;
  Container c(o);
  for (const ParamValues& bad : {ParamValues{{"mode", std::string("both")}}, ParamValues{{"lidar_weight", 1.5}},
                                 ParamValues{{"alpha_radius_m", 0.0}}, ParamValues{{"min_points", int64_t{-1}}},
                                 ParamValues{{"viewing_origin", std::string("lidar")}}, ParamValues{{"alpha_m", 0.05}}}) {
    ComponentOptions so;
    so.name = "ranging";
    so.parameters = bad;
    EXPECT_THROW(c.add(kClass, so), std::invalid_argument) << bad.front().first;
  }
}

}  // namespace
