// The MotionFusion component (loaded by class name, container without DDS): a test source publishes the rig's
// /tf_static, FusionSync-style IMU slices and ObjectPointsArrays of a constructed scene seen from a rig that moves
// by a known motion; the MotionEstimates must carry the registrations, the gyro comparison, the per-object
// weights and the base_link odometry increment, the obstacle cloud every object's points with weights summing to
// one; bad input (malformed clouds, NaN points, a missing or malformed IMU slice, time going back, no extrinsics)
// is counted and every frame still goes out. The gyro bias: estimated while the rig stands (FusionSync-style
// slices with accelerometer columns, the simulator's noise densities), published in the stage's counters and
// subtracted from the gyro; not estimated while the registration sees the rig move.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "corn_msgs/msg/MotionEstimate.h"
#include "corn_msgs/msg/ObjectPointsArray.h"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/common/transform.hpp"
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
namespace sm = corn_msgs::msg::SensorMotion_Constants;
namespace me = corn_msgs::msg::MotionEstimate_Constants;
namespace ow = corn_msgs::msg::ObjectWeight_Constants;

constexpr const char* kClass = "cornfusion::fusion::MotionFusion";
constexpr const char* kOptical = "camera_color_optical_frame";
constexpr int64_t kT0 = 1'000'000'000'000;
constexpr int64_t kPeriod = 100'000'000;  // 10 Hz
constexpr double kDeg = 3.14159265358979323846 / 180.0;

std_msgs::msg::Header header(int64_t t, const std::string& frame) {
  std_msgs::msg::Header h;
  h.stamp(cc::from_nanoseconds(t));
  h.frame_id(frame);
  return h;
}

/// base_link -> camera optical (x_opt = -y_base, y_opt = -z_base, z_opt = x_base), camera 0.2 m ahead, 0.38 up.
Eigen::Isometry3d T_base_optical() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = -Eigen::Vector3d::UnitY();
  T.linear().col(1) = -Eigen::Vector3d::UnitZ();
  T.linear().col(2) = Eigen::Vector3d::UnitX();
  T.translation() = Eigen::Vector3d(0.2, 0.0, 0.38);
  return T;
}
Eigen::Isometry3d T_base_imu() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.0, 0.0, 0.3);
  return T;
}

/// The robot's motion per frame in base_link: 1 cm forward, yaw 1 deg left.
Eigen::Isometry3d base_step() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(1.0 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.01, 0.0, 0.0);
  return T;
}

using Points = std::vector<Eigen::Vector3d>;

/// Leaf-like patches in base_link (world = base_link of frame 0): three leaves and a stalk 0.8-1.3 m ahead.
std::vector<std::pair<Points, Points>> world_objects() {
  std::vector<std::pair<Points, Points>> out;
  const Eigen::Vector3d centres[4] = {{0.9, 0.25, 0.3}, {1.1, -0.2, 0.45}, {1.4, 0.05, 0.2}, {1.3, -0.35, 0.35}};
  const double tilts[4] = {0.6, -0.8, 1.2, 0.3};
  for (int k = 0; k < 4; ++k) {
    Points lidar, depth;
    for (int pass = 0; pass < 2; ++pass) {
      const int nu = pass == 0 ? 30 : 25, nv = pass == 0 ? 4 : 25;
      for (int i = 0; i < nu; ++i) {
        for (int j = 0; j < nv; ++j) {
          const double u = -0.1 + 0.2 * i / (nu - 1), v = -0.1 + 0.2 * j / (nv - 1);
          const Eigen::Vector3d p = centres[k] + Eigen::Vector3d(2.0 * u * u + tilts[k] * v + 0.5 * u * v, u, v);
          (pass == 0 ? lidar : depth).push_back(p);
        }
      }
    }
    out.emplace_back(lidar, depth);
  }
  return out;
}

/// The pose of base_link in the world at frame i (i steps).
Eigen::Isometry3d pose(int i) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int k = 0; k < i; ++k) T = T * base_step();
  return T;
}

sensor_msgs::msg::PointCloud2 cloud(const std_msgs::msg::Header& h, const Points& pts, const Eigen::Isometry3d& T) {
  std::vector<Eigen::Vector3f> f;
  for (const auto& p : pts) f.push_back((T * p).cast<float>());
  return cc::make_xyz_cloud(h, f);
}

/// Frame i's objects in the optical frame.
corn_msgs::msg::ObjectPointsArray frame_objects(int i, int64_t stamp) {
  corn_msgs::msg::ObjectPointsArray m;
  m.header(header(stamp, kOptical));
  const Eigen::Isometry3d T_opt_world = (pose(i) * T_base_optical()).inverse();
  uint32_t id = 256;
  for (const auto& [lidar, depth] : world_objects()) {
    corn_msgs::msg::ObjectPoints o;
    o.instance_id(id);
    id += 256;
    o.object_class(1);
    o.lidar_points(cloud(m.header(), lidar, T_opt_world));
    o.depth_points(cloud(m.header(), depth, T_opt_world));
    m.objects().push_back(std::move(o));
  }
  return m;
}

/// FusionSync's IMU table for the reference at `stamp`: samples at 200 Hz since the previous reference (and
/// one before it), the yaw rate of base_step().
sensor_msgs::msg::PointCloud2 imu_slice(int64_t stamp, bool with_wx = true) {
  namespace pf = sensor_msgs::msg::PointField_Constants;
  std::vector<cc::PointFieldSpec> fields = {{"time_offset_s", pf::FLOAT64}};
  if (with_wx) fields.push_back({"wx", pf::FLOAT64});
  fields.push_back({"wy", pf::FLOAT64});
  fields.push_back({"wz", pf::FLOAT64});
  const int n = 22;
  auto t = cc::make_point_cloud2(header(stamp, "imu_link"), fields, n);
  cc::PointCloud2Writer w(t);
  for (int k = 0; k < n; ++k) {
    w.set(w.field("time_offset_s"), k, -0.105 + 0.005 * k);
    if (with_wx) w.set(w.field("wx"), k, 0.0);
    w.set(w.field("wy"), k, 0.0);
    w.set(w.field("wz"), k, 1.0 * kDeg / 0.1);
  }
  return t;
}

/// A standing IMU at 200 Hz since kT0 (sample k at kT0 + 5 ms k): gyro = bias + white noise, accelerometer =
/// gravity (+z) + a small bias + white noise, at the simulator's (BMI088-class) noise densities.
struct StandingImu {
  static constexpr double kGyroDensity = 2.4e-4, kAccelDensity = 1.9e-3, kRateHz = 200.0;
  Eigen::Vector3d gyro_bias{1e-3, -2e-3, 3e-3};
  std::vector<Eigen::Vector3d> gyro, accel;
  explicit StandingImu(int n, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0.0, kGyroDensity * std::sqrt(kRateHz)), a(0.0, kAccelDensity * std::sqrt(kRateHz));
    for (int k = 0; k < n; ++k) {
      gyro.push_back(gyro_bias + Eigen::Vector3d(g(rng), g(rng), g(rng)));
      accel.push_back(Eigen::Vector3d(0.01, -0.005, 9.80665) + Eigen::Vector3d(a(rng), a(rng), a(rng)));
    }
  }
  /// FusionSync's slice of frame i (stamp kT0 + i kPeriod): its samples from the previous frame's stamp to its own,
  /// both included (frame 0: the sample at its stamp).
  sensor_msgs::msg::PointCloud2 slice(int i) const {
    namespace pf = sensor_msgs::msg::PointField_Constants;
    const int first = i == 0 ? 0 : 20 * (i - 1), last = 20 * i;
    const int64_t stamp = kT0 + i * kPeriod;
    auto t = cc::make_point_cloud2(header(stamp, "imu_link"),
                                   {{"time_offset_s", pf::FLOAT64}, {"wx", pf::FLOAT64}, {"wy", pf::FLOAT64}, {"wz", pf::FLOAT64},
                                    {"ax", pf::FLOAT64}, {"ay", pf::FLOAT64}, {"az", pf::FLOAT64}},
                                   static_cast<std::size_t>(last - first + 1));
    cc::PointCloud2Writer w(t);
    const char* names[7] = {"time_offset_s", "wx", "wy", "wz", "ax", "ay", "az"};
    for (int k = first; k <= last; ++k) {
      const auto row = static_cast<std::size_t>(k - first);
      const double v[7] = {1e-9 * static_cast<double>(int64_t{5'000'000} * k - i * kPeriod),
                           gyro[k].x(), gyro[k].y(), gyro[k].z(), accel[k].x(), accel[k].y(), accel[k].z()};
      for (int c = 0; c < 7; ++c) w.set(w.field(names[c]), row, v[c]);
    }
    return t;
  }
};

geometry_msgs::msg::TransformStamped transform(const std::string& child, const Eigen::Isometry3d& T) {
  geometry_msgs::msg::TransformStamped m;
  m.header(header(kT0, "base_link"));
  m.child_frame_id(child);
  m.transform(cc::to_transform_msg(T));
  return m;
}

class Source : public cornfusion::runtime::Component {
 public:
  explicit Source(const ComponentContext& ctx) : Component(ctx) {
    objects = publisher<corn_msgs::msg::ObjectPointsArray>("/stalks/objects", Qos::reliable());
    imu = publisher<sensor_msgs::msg::PointCloud2>("/fusion/sync/imu", Qos::reliable());
    tf = publisher<tf2_msgs::msg::TFMessage>("/tf_static", Qos::latched());
  }
  void publish_tf() {
    tf2_msgs::msg::TFMessage m;
    m.transforms().push_back(transform(kOptical, T_base_optical()));
    m.transforms().push_back(transform("imu_link", T_base_imu()));
    tf.publish(std::move(m));
  }
  Publisher<corn_msgs::msg::ObjectPointsArray> objects;
  Publisher<sensor_msgs::msg::PointCloud2> imu;
  Publisher<tf2_msgs::msg::TFMessage> tf;
};

struct Recorded {
  std::mutex mutex;
  std::vector<std::shared_ptr<const corn_msgs::msg::MotionEstimate>> motion;
  std::vector<std::shared_ptr<const sensor_msgs::msg::PointCloud2>> obstacles;
};

class Sink : public cornfusion::runtime::Component {
 public:
  Sink(const ComponentContext& ctx, std::shared_ptr<Recorded> rec) : Component(ctx), rec_(std::move(rec)) {
    Qos q = Qos::reliable();
    q.depth = 1000;
    subscribe<corn_msgs::msg::MotionEstimate>("/fusion/motion", q, [this](std::shared_ptr<const corn_msgs::msg::MotionEstimate> m) {
      std::lock_guard<std::mutex> lock(rec_->mutex);
      rec_->motion.push_back(std::move(m));
    });
    subscribe<sensor_msgs::msg::PointCloud2>("/fusion/obstacles", q, [this](std::shared_ptr<const sensor_msgs::msg::PointCloud2> m) {
      std::lock_guard<std::mutex> lock(rec_->mutex);
      rec_->obstacles.push_back(std::move(m));
    });
  }

 private:
  std::shared_ptr<Recorded> rec_;
};

class MotionFusionComponentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void start(ParamValues params = {}, bool with_tf = true) {
    ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr)
        << "libcornfusion_fusion_component.so not found in " << CORNFUSION_BINARY_DIR << "/lib/components";
    ContainerOptions o;
    o.dds.enabled = false;
    o.diagnostics_period_s = 0.0;
    c_ = std::make_unique<Container>(o);
    rec_ = std::make_shared<Recorded>();
    c_->add_factory([this](const ComponentContext& ctx) { return std::make_unique<Sink>(ctx, rec_); },
                    ComponentOptions{"sink", "/", {}, {}, {}, {}, false});
    ComponentOptions so;
    so.name = "motion";
    so.parameters = std::move(params);
    stage_ = &c_->add(kClass, so);
    src_ = static_cast<Source*>(&c_->add_factory([](const ComponentContext& ctx) { return std::make_unique<Source>(ctx); },
                                                 ComponentOptions{"source", "/", {}, {}, {}, {}, false}));
    c_->start();
    if (with_tf) {
      src_->publish_tf();
      // The tree is set when the stage has taken the latched message; a frame processed before would miss it.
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
  std::size_t outputs() {
    std::lock_guard<std::mutex> lock(rec_->mutex);
    return rec_->motion.size();
  }
  void wait_outputs(std::size_t n) {
    ASSERT_TRUE(Container::wait_for([&] { return outputs() >= n && count("frames_out") >= n; }, std::chrono::seconds(20)))
        << outputs() << " of " << n;
  }
  /// Frame i: its IMU slice (optional) then its objects.
  void send(int i, bool with_imu = true, int64_t stamp = -1) {
    if (stamp < 0) stamp = kT0 + i * kPeriod;
    if (with_imu) src_->imu.publish(imu_slice(stamp));
    src_->objects.publish(frame_objects(i, stamp));
  }
  std::shared_ptr<const corn_msgs::msg::MotionEstimate> motion(std::size_t i) {
    std::lock_guard<std::mutex> lock(rec_->mutex);
    return rec_->motion.at(i);
  }
  std::shared_ptr<const sensor_msgs::msg::PointCloud2> obstacles(std::size_t i) {
    std::lock_guard<std::mutex> lock(rec_->mutex);
    return rec_->obstacles.at(i);
  }

  std::unique_ptr<Container> c_;
  std::shared_ptr<Recorded> rec_;
  cornfusion::runtime::Component* stage_ = nullptr;
  Source* src_ = nullptr;
};

double angle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

/// Sum of the weights per instance_id of an obstacle cloud.
std::map<uint32_t, double> weight_sums(const sensor_msgs::msg::PointCloud2& c) {
  const cc::PointCloud2View v(c);
  std::map<uint32_t, double> s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    s[static_cast<uint32_t>(v.value(v.field("instance_id"), i))] += v.value(v.field("weight"), i);
  }
  return s;
}

TEST_F(MotionFusionComponentTest, EstimatesTheRigMotionWeighsTheObjectsAndPublishesTheObstacleCloud) {
  start();
  for (int i = 0; i < 3; ++i) send(i);
  wait_outputs(3);
  const auto first = motion(0);
  EXPECT_EQ(cc::to_nanoseconds(first->header().stamp()), kT0);
  EXPECT_EQ(first->header().frame_id(), kOptical);
  ASSERT_EQ(first->sensors().size(), 2u);
  EXPECT_EQ(first->sensors()[0].status(), sm::STATUS_MISSING);  // no previous frame
  EXPECT_EQ(first->base_link_motion_status(), me::BASE_MISSING);
  ASSERT_EQ(first->objects().size(), 4u);
  EXPECT_EQ(first->objects()[0].fusion_case(), ow::CASE_NONE);
  for (std::size_t i = 1; i < 3; ++i) {
    SCOPED_TRACE(i);
    const auto m = motion(i);
    EXPECT_EQ(cc::to_nanoseconds(m->previous_stamp()), kT0 + static_cast<int64_t>(i - 1) * kPeriod);
    EXPECT_EQ(m->fusion_mode(), "inverse_error");
    EXPECT_GT(m->imu_samples(), 19u);
    // The gyro's rotation in base_link: 1 deg about z.
    EXPECT_NEAR(m->imu_rotation_rad().z(), 1.0 * kDeg, 1e-9);
    EXPECT_NEAR(std::hypot(m->imu_rotation_rad().x(), m->imu_rotation_rad().y()), 0.0, 1e-12);
    ASSERT_EQ(m->sensors().size(), 2u);
    double wsum = 0.0;
    for (const auto& s : m->sensors()) {
      EXPECT_EQ(s.status(), sm::STATUS_OK) << s.sensor();
      EXPECT_EQ(s.frame_id(), kOptical);
      const double e = std::sqrt(s.rotation_error_rad().x() * s.rotation_error_rad().x() +
                                 s.rotation_error_rad().y() * s.rotation_error_rad().y() +
                                 s.rotation_error_rad().z() * s.rotation_error_rad().z());
      // The depth points are re-sampled per frame by the 1 cm voxel-nearest downsampling (other points after the
      // motion), so the two sets are not the same points: 0.25 deg (the LiDAR's sets are exact: well below it).
      EXPECT_LT(e, 0.25 * kDeg) << s.sensor();
      EXPECT_GT(s.iterations(), 0u);
      EXPECT_GT(s.points(), 0u);
      wsum += s.weight();
    }
    EXPECT_EQ(m->sensors()[0].sensor(), "lidar");
    EXPECT_EQ(m->sensors()[1].sensor(), "depth");
    EXPECT_NEAR(wsum, 1.0, 1e-12);
    ASSERT_EQ(m->objects().size(), 4u);
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(m->objects()[k].instance_id(), 256u * (k + 1));
      EXPECT_EQ(m->objects()[k].fusion_case(), ow::CASE_BOTH);
      EXPECT_NEAR(m->objects()[k].lidar_weight() + m->objects()[k].depth_weight(), 1.0, 1e-12);
    }
    // The odometry increment of base_link is the robot's step.
    EXPECT_EQ(m->base_link_motion_status(), me::BASE_OK);
    const auto T = cc::to_isometry(m->base_link_motion());
    ASSERT_TRUE(T);
    EXPECT_LT((T->translation() - base_step().translation()).norm(), 2e-3);
    EXPECT_LT(angle(T->linear().transpose() * base_step().linear()), 1e-6);
  }
  // The obstacle cloud: base_link, every object, weights summing to 1 per object, points where the objects are.
  const auto c = obstacles(2);
  EXPECT_EQ(c->header().frame_id(), "base_link");
  const cc::PointCloud2View v(*c);
  for (const char* f : {"x", "y", "z", "weight", "sensor", "instance_id"}) EXPECT_NE(v.find(f), nullptr) << f;
  const auto sums = weight_sums(*c);
  ASSERT_EQ(sums.size(), 4u);
  for (const auto& [id, w] : sums) EXPECT_NEAR(w, 1.0, 1e-5) << id;
  const Eigen::Isometry3d T_base_world = pose(2).inverse();
  const Eigen::Vector3d first_leaf = T_base_world * Eigen::Vector3d(0.9, 0.25, 0.3);
  double nearest = 1e9;
  for (std::size_t i = 0; i < v.size(); ++i) nearest = std::min(nearest, (v.xyz(i).cast<double>() - first_leaf).norm());
  EXPECT_LT(nearest, 0.03);
  EXPECT_EQ(count("frames_in"), 3u);
  EXPECT_EQ(count("frames_out"), 3u);
  EXPECT_EQ(count("imu_missing"), 0u);
}

// object_noise_model through the component: both sensors weigh in on every frame with points, the first one
// too (no registration needed), each object followed from frame to frame; its LiDAR sigma comes from the model
// for its first history_min_frames - 1 frames, then from its disagreement with the depth camera.
TEST_F(MotionFusionComponentTest, ObjectNoiseModelWeighsEveryFrameAndLearnsFromTheObjectsHistory) {
  start({{"fusion_mode", std::string("object_noise_model")}});
  for (int i = 0; i < 5; ++i) send(i);
  wait_outputs(5);
  for (std::size_t i = 0; i < 5; ++i) {
    SCOPED_TRACE(i);
    const auto m = motion(i);
    EXPECT_EQ(m->fusion_mode(), "object_noise_model");
    ASSERT_EQ(m->objects().size(), 4u);
    for (const auto& o : m->objects()) {
      EXPECT_EQ(o.fusion_case(), ow::CASE_BOTH);
      EXPECT_GT(o.depth_weight(), 0.0);
      EXPECT_GT(o.lidar_weight(), 0.0);
      EXPECT_NEAR(o.lidar_weight() + o.depth_weight(), 1.0, 1e-12);
    }
  }
  // 4 objects with LiDAR points in each of 5 frames: the model for frames 1-2, the history for frames 3-5.
  EXPECT_EQ(count("objects_lidar_sigma_from_model"), 8u);
  EXPECT_EQ(count("objects_lidar_sigma_from_history"), 12u);
  EXPECT_EQ(count("frames_out"), 5u);
}

TEST_F(MotionFusionComponentTest, BadInputIsCountedAndEveryFrameStillGoesOut) {
  start({{"max_pending_frames", int64_t{1}}});
  send(0);
  wait_outputs(1);
  // A malformed LiDAR cloud and NaN depth points in frame 1.
  auto m1 = frame_objects(1, kT0 + kPeriod);
  m1.objects()[0].lidar_points().data().resize(7);
  std::vector<Eigen::Vector3f> bad = {{std::numeric_limits<float>::quiet_NaN(), 0.f, 1.f}, {0.f, 0.f, 1.f}};
  m1.objects()[1].depth_points(cc::make_xyz_cloud(m1.header(), bad));
  src_->imu.publish(imu_slice(kT0 + kPeriod));
  src_->objects.publish(std::move(m1));
  wait_outputs(2);
  EXPECT_EQ(count("malformed_lidar_truncated_data"), 1u);
  EXPECT_EQ(count("non_finite_points"), 1u);
  // Frame 2 without its IMU slice: it waits; frame 3 arrives (max_pending_frames 1) and frame 2 goes out without
  // gyro, its sensors registered but without weights.
  send(2, /*with_imu=*/false);
  send(3);
  wait_outputs(4);
  EXPECT_EQ(count("imu_missing"), 1u);
  const auto m2 = motion(2);
  EXPECT_EQ(cc::to_nanoseconds(m2->header().stamp()), kT0 + 2 * kPeriod);
  EXPECT_EQ(m2->imu_samples(), 0u);
  EXPECT_EQ(m2->objects()[0].fusion_case(), ow::CASE_NONE);
  // Frame 3 integrates its own slice only (the interval from frame 2).
  EXPECT_EQ(motion(3)->objects()[2].fusion_case(), ow::CASE_BOTH);
  // A malformed IMU table (no wx) for frame 4.
  src_->imu.publish(imu_slice(kT0 + 4 * kPeriod, /*with_wx=*/false));
  src_->objects.publish(frame_objects(4, kT0 + 4 * kPeriod));
  wait_outputs(5);
  EXPECT_EQ(count("malformed_imu_missing_field"), 1u);
  EXPECT_EQ(motion(4)->objects()[0].fusion_case(), ow::CASE_NONE);
  // Time going back: the stage starts over.
  send(5, true, kT0 + 2 * kPeriod + 50'000'000);
  wait_outputs(6);
  EXPECT_EQ(count("time_reset"), 1u);
  EXPECT_EQ(motion(5)->sensors()[1].status(), sm::STATUS_MISSING);
  EXPECT_EQ(count("frames_out"), 6u);
}

// A stage slower than the frame rate: the IMU slices' subscription runs ahead of the frames'. Slices of frames
// not processed yet are kept (up to max_imu_slices), so every frame still gets its gyro comparison.
TEST_F(MotionFusionComponentTest, SlicesArrivingFarAheadOfTheirFramesAreKept) {
  for (const int64_t keep : {int64_t{50}, int64_t{5}}) {
    SCOPED_TRACE(keep);
    start({{"max_imu_slices", keep}});
    const int n = 10;
    for (int i = 0; i < n; ++i) src_->imu.publish(imu_slice(kT0 + i * kPeriod));
    ASSERT_TRUE(Container::wait_for([&] { return count("imu_slices_in") == n; }, std::chrono::seconds(5)));
    for (int i = 0; i < n; ++i) src_->objects.publish(frame_objects(i, kT0 + i * kPeriod));
    wait_outputs(static_cast<std::size_t>(n));
    if (keep == 50) {
      EXPECT_EQ(count("imu_missing"), 0u);
      EXPECT_EQ(count("imu_slices_dropped"), 0u);
      for (int i = 1; i < n; ++i) EXPECT_EQ(motion(static_cast<std::size_t>(i))->objects()[0].fusion_case(), ow::CASE_BOTH) << i;
    } else {  // too few kept: the oldest frames lose theirs, counted
      EXPECT_EQ(count("imu_slices_dropped"), 5u);
      EXPECT_GE(count("imu_missing"), 4u);
    }
    c_->shutdown(true);
    c_.reset();
  }
}

TEST_F(MotionFusionComponentTest, WithoutExtrinsicsTheCloudStaysInThePointsFrame) {
  start({}, /*with_tf=*/false);
  send(0);
  send(1);
  wait_outputs(2);
  EXPECT_GE(count("extrinsics_missing"), 2u);
  EXPECT_EQ(obstacles(1)->header().frame_id(), kOptical);
  EXPECT_EQ(motion(1)->base_link_motion_status(), me::BASE_MISSING);
  // No gyro comparison without R_optical_imu: registered, no weights.
  EXPECT_EQ(motion(1)->sensors()[0].status(), sm::STATUS_OK);
  EXPECT_EQ(motion(1)->objects()[0].fusion_case(), ow::CASE_NONE);
}

// The rig stands (frames without objects: no registration, the gyro alone) for 6 s. With estimate_stationary the
// stage's counters carry the estimate within 4 of its published standard errors of the true bias and the gyro
// of the last 2 s integrates to ~0 within the budget of what remains (white noise N^2 T + (sigma T)^2); with
// fixed (gyro_bias_rad_s 0) the bias stays in: 3e-3 rad/s x 2 s.
TEST_F(MotionFusionComponentTest, GyroBiasIsEstimatedPublishedAndUsedWhileTheRigStands) {
  for (const std::string mode : {"estimate_stationary", "fixed"}) {
    SCOPED_TRACE(mode);
    start({{"gyro_bias_mode", mode}});
    const int n = 60;
    const StandingImu imu(20 * n + 1, 21);
    for (int i = 0; i < n; ++i) {
      src_->imu.publish(imu.slice(i));
      corn_msgs::msg::ObjectPointsArray empty;
      empty.header(header(kT0 + i * kPeriod, kOptical));
      src_->objects.publish(std::move(empty));
      wait_outputs(static_cast<std::size_t>(i + 1));  // one frame at a time: the stage's queues stay short
    }
    double yaw_last_2s = 0.0;
    for (int i = n - 20; i < n; ++i) {
      const auto m = motion(static_cast<std::size_t>(i));
      EXPECT_EQ(m->base_link_motion_status(), me::BASE_ROTATION_ONLY);
      yaw_last_2s += m->imu_rotation_rad().z();
    }
    const double noise = StandingImu::kGyroDensity * std::sqrt(2.0);  // white noise over 2 s [rad]
    const auto c = stage_->counters();
    if (mode == "fixed") {
      EXPECT_EQ(c.count("gyro_bias_estimated"), 0u);
      EXPECT_NEAR(yaw_last_2s, imu.gyro_bias.z() * 2.0, 4.0 * noise);
    } else {
      EXPECT_EQ(c.at("gyro_bias_estimated"), 1u);
      EXPECT_GE(c.at("gyro_bias_stationary_periods"), 1u);
      EXPECT_GE(c.at("gyro_bias_windows_used"), 20u);
      EXPECT_EQ(c.at("imu_slices_in"), static_cast<uint64_t>(n));
      const char* axes[3] = {"x", "y", "z"};
      double sigma_z = 0.0;
      for (int k = 0; k < 3; ++k) {
        const std::string a = std::string("gyro_bias_") + axes[k];
        const double b = 1e-6 * (static_cast<double>(c.at(a + "_pos_urad_s")) - static_cast<double>(c.at(a + "_neg_urad_s")));
        const double sigma = 1e-6 * static_cast<double>(c.at(a + "_sigma_urad_s"));
        EXPECT_GT(sigma, 0.0);
        EXPECT_LT(sigma, 2.0 * StandingImu::kGyroDensity / std::sqrt(2.0));  // at least 2 s of the 6 used
        EXPECT_NEAR(b, imu.gyro_bias[k], 4.0 * sigma) << axes[k];
        if (k == 2) sigma_z = sigma;
      }
      EXPECT_LT(std::abs(yaw_last_2s), 4.0 * std::hypot(noise, sigma_z * 2.0));
    }
    c_->shutdown(true);
    c_.reset();
  }
}

// The registration sees the rig drive 1 cm per 0.1 s frame while the IMU shows a stand (a constant velocity
// looks the same to it): the stage marks the intervals moving, no window is used, the bias stays the fixed value.
TEST_F(MotionFusionComponentTest, NoGyroBiasEstimateWhileTheRegistrationSeesTheRigMove) {
  start();
  const int n = 25;
  const StandingImu imu(20 * n + 1, 22);
  for (int i = 0; i < n; ++i) {
    src_->imu.publish(imu.slice(i));
    src_->objects.publish(frame_objects(i, kT0 + i * kPeriod));
    wait_outputs(static_cast<std::size_t>(i + 1));
  }
  const auto c = stage_->counters();
  EXPECT_EQ(c.at("gyro_bias_estimated"), 0u);
  EXPECT_EQ(c.at("gyro_bias_windows_used"), 0u);
  EXPECT_GE(c.at("gyro_bias_windows_marked_moving"), 8u);  // ~12 windows of 0.2 s, the IMU's tests pass
  EXPECT_EQ(c.at("gyro_bias_z_pos_urad_s") + c.at("gyro_bias_z_neg_urad_s"), 0u);
}

}  // namespace
