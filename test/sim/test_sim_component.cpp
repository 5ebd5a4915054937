// The simulator component (cornfusion::sim::FieldSimulator, loaded from its library by class name) in
// a container without DDS, with a recording sink: every topic is published with stamps on the
// expected sim-time grid; the same seed gives bit-identical messages, another seed others; /tf_static
// reaches a subscriber that joins late.
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "corn_msgs/msg/GroundTruth.h"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "rosgraph_msgs/msg/Clock.h"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"
#include "std_msgs/msg/Header.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace {

using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ComponentOptions;
using cornfusion::runtime::Container;
using cornfusion::runtime::ContainerOptions;
using cornfusion::runtime::ParamValues;
using cornfusion::runtime::Qos;

template <typename T>
using Msgs = std::vector<std::shared_ptr<const T>>;

/// What a Sink received, per topic.
struct Recorded {
  std::mutex mutex;
  Msgs<rosgraph_msgs::msg::Clock> clock;
  Msgs<sensor_msgs::msg::Image> color, depth, instance, object_class, true_depth;
  Msgs<sensor_msgs::msg::CameraInfo> info;
  Msgs<sensor_msgs::msg::PointCloud2> lidar, lidar_labels;
  Msgs<sensor_msgs::msg::Imu> imu;
  Msgs<tf2_msgs::msg::TFMessage> tf_static;
  Msgs<corn_msgs::msg::GroundTruth> pose;

  template <typename T>
  std::size_t size(const Msgs<T>& v) {
    std::lock_guard<std::mutex> lock(mutex);
    return v.size();
  }
};

/// Records every message of the simulator's topics (queues deep enough to lose nothing).
class Sink : public cornfusion::runtime::Component {
 public:
  Sink(const ComponentContext& ctx, std::shared_ptr<Recorded> rec, bool only_tf_static)
      : Component(ctx), rec_(std::move(rec)) {
    subscribe_into("/tf_static", Qos::latched(), rec_->tf_static);
    if (only_tf_static) return;
    Qos stream = Qos::sensor_data();
    stream.depth = 100000;
    Qos reliable = Qos::reliable();
    reliable.depth = 100000;
    subscribe_into("/clock", reliable, rec_->clock);
    subscribe_into("/camera/color/image_raw", stream, rec_->color);
    subscribe_into("/camera/aligned_depth_to_color/image_raw", stream, rec_->depth);
    subscribe_into("/camera/color/camera_info", stream, rec_->info);
    subscribe_into("/lidar/points", stream, rec_->lidar);
    subscribe_into("/imu/data", stream, rec_->imu);
    subscribe_into("/ground_truth/instance_image", stream, rec_->instance);
    subscribe_into("/ground_truth/class_image", stream, rec_->object_class);
    subscribe_into("/ground_truth/depth", stream, rec_->true_depth);
    subscribe_into("/ground_truth/lidar_labels", stream, rec_->lidar_labels);
    subscribe_into("/ground_truth/frame", reliable, rec_->pose);
  }

 private:
  template <typename T>
  void subscribe_into(const std::string& topic, const Qos& qos, Msgs<T>& into) {
    subscribe<T>(topic, qos, [this, &into](std::shared_ptr<const T> m) {
      std::lock_guard<std::mutex> lock(rec_->mutex);
      into.push_back(std::move(m));
    });
  }
  std::shared_ptr<Recorded> rec_;
};

constexpr const char* kClass = "cornfusion::sim::FieldSimulator";
// A small field, a small camera, a coarse LiDAR: 0.3 s of sim time = 10 camera frames (t = 0 .. 0.3 s),
// 3 sweeps (ending at 0.1, 0.2, 0.3 s), 61 IMU samples (t = 0 .. 0.3 s).
constexpr std::size_t kFrames = 10, kSweeps = 3, kImu = 61;

ParamValues small_sim(int64_t seed) {
  return ParamValues{{"seed", seed},
                     {"free_running", true},
                     {"duration_s", 0.3},
                     {"start_delay_s", 0.1},
                     {"camera_width", int64_t{160}},
                     {"camera_height", int64_t{120}},
                     {"rows_per_side", int64_t{1}},
                     {"plants_per_row", int64_t{6}},
                     {"lidar_horizontal_resolution_deg", 1.0}};
}

ContainerOptions container_options() {
  ContainerOptions o;
  o.dds.enabled = false;
  o.use_sim_time = true;
  o.diagnostics_period_s = 0.0;
  return o;
}

class SimComponentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void SetUp() override {
    ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr)
        << "libcornfusion_sim_components.so not found in " << CORNFUSION_BINARY_DIR << "/lib/components";
  }

  static bool finished(const cornfusion::runtime::Component& sim) {
    const auto c = sim.counters();
    return c.count("finished") > 0 || c.count("errors") > 0;
  }

  /// Runs the small simulation to its end and returns everything the sink got.
  static std::shared_ptr<Recorded> run(ParamValues params) {
    auto rec = std::make_shared<Recorded>();
    Container c(container_options());
    c.add_factory([rec](const ComponentContext& ctx) { return std::make_unique<Sink>(ctx, rec, false); },
                  ComponentOptions{"sink", "/", {}, {}, {}, {}, false});
    ComponentOptions so;
    so.name = "simulator";
    so.parameters = std::move(params);
    auto& sim = c.add(kClass, so);
    c.start();
    EXPECT_TRUE(Container::wait_for([&] { return finished(sim); }, std::chrono::seconds(60)));
    EXPECT_EQ(sim.counters().count("errors"), 0u);
    EXPECT_TRUE(Container::wait_for(
        [&] { return rec->size(rec->color) == kFrames && rec->size(rec->lidar) == kSweeps && rec->size(rec->imu) == kImu &&
                     rec->size(rec->pose) == kFrames && rec->size(rec->instance) == kFrames &&
                     rec->size(rec->object_class) == kFrames &&
                     rec->size(rec->true_depth) == kFrames && rec->size(rec->lidar_labels) == kSweeps; },
        std::chrono::seconds(20)));
    c.shutdown(true);
    return rec;
  }
};

int64_t stamp_ns(const std_msgs::msg::Header& h) { return cornfusion::common::to_nanoseconds(h.stamp()); }
int64_t grid_ns(std::size_t k, double rate_hz) {
  return static_cast<int64_t>(std::llround(static_cast<double>(k) * 1e9 / rate_hz));
}

TEST_F(SimComponentTest, PublishesEveryTopicWithConsistentStamps) {
  // The depth model's parameters that the depth check below relies on, set rather than taken from the defaults.
  constexpr double kDepthK = 0.01;
  auto params = small_sim(3);
  params.emplace_back("depth_rms_k_per_m", kDepthK);
  params.emplace_back("depth_correlated_fraction", 0.0);  // independent pixels: each error one bounded normal draw
  const auto rec = run(params);
  ASSERT_EQ(rec->color.size(), kFrames);
  ASSERT_EQ(rec->depth.size(), kFrames);
  ASSERT_EQ(rec->info.size(), kFrames);
  ASSERT_EQ(rec->instance.size(), kFrames);
  ASSERT_EQ(rec->pose.size(), kFrames);
  ASSERT_EQ(rec->lidar.size(), kSweeps);
  ASSERT_EQ(rec->imu.size(), kImu);
  ASSERT_EQ(rec->tf_static.size(), 1u);

  // /clock: strictly increasing, from the first event (0) to the end (0.3 s).
  ASSERT_FALSE(rec->clock.empty());
  EXPECT_EQ(cornfusion::common::to_nanoseconds(rec->clock.front()->clock()), 0);
  EXPECT_EQ(cornfusion::common::to_nanoseconds(rec->clock.back()->clock()), 300'000'000);
  for (std::size_t i = 1; i < rec->clock.size(); ++i) {
    EXPECT_LT(cornfusion::common::to_nanoseconds(rec->clock[i - 1]->clock()),
              cornfusion::common::to_nanoseconds(rec->clock[i]->clock()));
  }

  // Camera frame k: colour, depth, camera info, instance image and true pose share the stamp k / 30 s.
  for (std::size_t k = 0; k < kFrames; ++k) {
    const int64_t t = grid_ns(k, 30.0);
    const auto& color = *rec->color[k];
    EXPECT_EQ(stamp_ns(color.header()), t) << k;
    EXPECT_EQ(stamp_ns(rec->depth[k]->header()), t) << k;
    EXPECT_EQ(stamp_ns(rec->info[k]->header()), t) << k;
    EXPECT_EQ(stamp_ns(rec->instance[k]->header()), t) << k;
    EXPECT_EQ(stamp_ns(rec->pose[k]->header()), t) << k;
    EXPECT_EQ(color.header().frame_id(), "camera_color_optical_frame");
    EXPECT_EQ(rec->depth[k]->header().frame_id(), "camera_color_optical_frame");
    EXPECT_EQ(color.encoding(), "rgb8");
    EXPECT_EQ(rec->depth[k]->encoding(), "16UC1");
    EXPECT_EQ(rec->instance[k]->encoding(), "32SC1");
    EXPECT_EQ(color.width(), 160u);
    EXPECT_EQ(color.height(), 120u);
    EXPECT_EQ(rec->depth[k]->width(), 160u);
    EXPECT_EQ(rec->instance[k]->data().size(), 160u * 120u * 4u);
    EXPECT_EQ(rec->info[k]->width(), 160u);
    EXPECT_EQ(rec->info[k]->height(), 120u);
    EXPECT_GT(rec->info[k]->k()[0], 0.0);
  }
  // The class image: mono8, same stamp; every pixel's class is its instance's class (a leaf or stalk
  // where the instance id is one of the truth's objects, soil/nothing = 0 elsewhere or on soil ids).
  ASSERT_EQ(rec->object_class.size(), kFrames);
  for (std::size_t k = 0; k < kFrames; ++k) {
    const auto& cls = *rec->object_class[k];
    EXPECT_EQ(stamp_ns(cls.header()), grid_ns(k, 30.0)) << k;
    EXPECT_EQ(cls.encoding(), "mono8");
    ASSERT_EQ(cls.data().size(), 160u * 120u);
    const auto& ids = rec->instance[k]->data();
    std::map<int32_t, uint8_t> class_of_id;
    std::size_t inconsistent = 0, leaf = 0;
    for (std::size_t i = 0; i < cls.data().size(); ++i) {
      int32_t id = 0;
      std::memcpy(&id, ids.data() + 4 * i, 4);
      const uint8_t c = cls.data()[i];
      EXPECT_LE(c, 2u);
      leaf += c == 1;
      const auto [it, fresh] = class_of_id.emplace(id, c);
      inconsistent += !fresh && it->second != c;
    }
    EXPECT_EQ(inconsistent, 0u) << "frame " << k << ": one instance id with two classes";
    EXPECT_GT(leaf, 0u) << k;
    EXPECT_EQ(class_of_id[0], 0u) << "id 0 (nothing) must be class 0";
    if (k % 3 == 0) {
      for (const auto& o : rec->pose[k]->objects()) {
        EXPECT_EQ(class_of_id[static_cast<int32_t>(o.instance_id())], o.object_class()) << "frame " << k;
      }
    }
  }
  // Per-object truth with every 3rd frame (truth_every_n_frames = 3, someone subscribes): the leaves and stalks
  // of the instance image, with their pixel counts.
  for (std::size_t k = 0; k < kFrames; ++k) {
    const auto& gt = *rec->pose[k];
    if (k % 3 != 0) {
      EXPECT_TRUE(gt.objects().empty()) << k;
      continue;
    }
    ASSERT_FALSE(gt.objects().empty()) << k;
    std::map<int32_t, uint32_t> px;
    const auto& ids = rec->instance[k]->data();
    for (std::size_t i = 0; i + 3 < ids.size(); i += 4) {
      int32_t id = 0;
      std::memcpy(&id, ids.data() + i, 4);
      ++px[id];
    }
    for (const auto& o : gt.objects()) {
      EXPECT_EQ(o.visible_pixels(), px[static_cast<int32_t>(o.instance_id())]) << "frame " << k << " id " << o.instance_id();
      EXPECT_TRUE(o.object_class() == 1 || o.object_class() == 2);
      EXPECT_GT(o.plant_id(), 0u);
      EXPECT_GT(o.mean_distance_m(), 0.0);
    }
  }
  // The robot moves forward (0.1 m/s) along +x.
  EXPECT_GT(rec->pose.back()->robot_pose().position().x(), rec->pose.front()->robot_pose().position().x() + 0.02);
  // Depth and instance images see something: valid depths, non-zero ids.
  {
    const auto& d = rec->depth.front()->data();
    std::size_t valid = 0;
    for (std::size_t i = 0; i + 1 < d.size(); i += 2) valid += (d[i] | d[i + 1]) != 0;
    EXPECT_GT(valid, d.size() / 2 / 4);
    const auto& ids = rec->instance.front()->data();
    std::size_t nonzero = 0;
    for (std::size_t i = 0; i + 3 < ids.size(); i += 4) nonzero += (ids[i] | ids[i + 1] | ids[i + 2] | ids[i + 3]) != 0;
    EXPECT_GT(nonzero, ids.size() / 4 / 4);
  }

  // LiDAR sweep k: stamp = sweep start k / 10 s, lidar_link, the six ROS driver fields.
  for (std::size_t k = 0; k < kSweeps; ++k) {
    const auto& cloud = *rec->lidar[k];
    EXPECT_EQ(stamp_ns(cloud.header()), grid_ns(k, 10.0));
    EXPECT_EQ(cloud.header().frame_id(), "lidar_link");
    EXPECT_GT(cloud.width(), 300u);  // a small field: most beams see the sky
    std::vector<std::string> names;
    for (const auto& f : cloud.fields()) names.push_back(f.name());
    EXPECT_EQ(names, (std::vector<std::string>{"x", "y", "z", "intensity", "ring", "time"}));
    EXPECT_EQ(cloud.fields()[4].datatype(), sensor_msgs::msg::PointField_Constants::UINT16);

    // Ground truth per point: same stamp and order; what each beam hit, and its noise-free range, which
    // the measured point is within the LiDAR's error of (5 sigma of its +-5 cm = 2 sigma near, +-2 cm far).
    const auto& labels = *rec->lidar_labels[k];
    EXPECT_EQ(labels.header(), cloud.header());
    ASSERT_EQ(labels.width(), cloud.width());
    std::vector<std::string> label_names;
    for (const auto& f : labels.fields()) label_names.push_back(f.name());
    EXPECT_EQ(label_names, (std::vector<std::string>{"instance_id", "object_class", "range_true"}));
    std::size_t plant_points = 0;
    const cornfusion::common::PointCloud2View points(cloud);
    const cornfusion::common::PointCloud2View truth(labels);
    const auto& f_id = truth.field("instance_id");
    const auto& f_class = truth.field("object_class");
    const auto& f_range = truth.field("range_true");
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double cls = truth.value(f_class, i);
      const double range_true = truth.value(f_range, i);
      EXPECT_NE(truth.value(f_id, i), 0.0);
      EXPECT_LE(cls, 2.0);
      plant_points += cls != 0.0;
      const double r = points.xyz(i).cast<double>().norm();
      EXPECT_NEAR(r, range_true, range_true < 0.5 ? 0.125 : 0.05) << "sweep " << k << " point " << i;
    }
    EXPECT_GT(plant_points, 0u);
  }
  // True depth (32FC1, metres) against the measured 16UC1 depth: within the D435 model's noise (sigma = k z^2,
  // k = kDepthK; without the correlated part the error is one normal draw, which stops at 3.7 sigma; + 1 mm
  // quantisation) wherever both are valid and the pixel is off the depth edges where the model makes flying
  // pixels (a 4-neighbour jumps by > 3 cm + 3 % of z, or has no return).
  {
    const auto& td = *rec->true_depth.front();
    const auto& md = *rec->depth.front();
    ASSERT_EQ(td.encoding(), "32FC1");
    ASSERT_EQ(td.data().size(), 160u * 120u * 4u);
    auto z_at = [&td](int u, int v) {
      float z = 0.0f;
      std::memcpy(&z, td.data().data() + 4 * (v * 160 + u), 4);
      return double{z};
    };
    std::size_t compared = 0, within = 0;
    for (int v = 1; v + 1 < 120; ++v) {
      for (int u = 1; u + 1 < 160; ++u) {
        uint16_t mm = 0;
        std::memcpy(&mm, md.data().data() + 2 * (v * 160 + u), 2);
        const double z = z_at(u, v);
        if (mm == 0 || !(z > 0.4)) continue;
        bool edge = false;
        for (const auto& [du, dv] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
          const double zn = z_at(u + du, v + dv);
          edge = edge || !(zn > 0.3) || std::abs(zn - z) > 0.03 + 0.03 * z;
        }
        if (edge) continue;
        ++compared;
        within += std::abs(mm * 1e-3 - z) <= 3.8 * kDepthK * z * z + 0.001;
      }
    }
    EXPECT_GT(compared, 1000u);
    EXPECT_EQ(within, compared);
  }

  // IMU sample k at k / 200 s, imu_link, gravity on +z (the robot is nearly level).
  for (std::size_t k = 0; k < kImu; ++k) {
    EXPECT_EQ(stamp_ns(rec->imu[k]->header()), grid_ns(k, 200.0));
    EXPECT_EQ(rec->imu[k]->header().frame_id(), "imu_link");
    EXPECT_NEAR(rec->imu[k]->linear_acceleration().z(), 9.80665, 0.5);
    EXPECT_EQ(rec->imu[k]->orientation_covariance()[0], -1.0);
  }

  // /tf_static: the three sensor frames under base_link.
  const auto& tf = *rec->tf_static.front();
  ASSERT_EQ(tf.transforms().size(), 3u);
  std::vector<std::string> children;
  for (const auto& t : tf.transforms()) {
    EXPECT_EQ(t.header().frame_id(), "base_link");
    children.push_back(t.child_frame_id());
  }
  EXPECT_EQ(children, (std::vector<std::string>{"lidar_link", "camera_color_optical_frame", "imu_link"}));
}

template <typename T>
void expect_identical(const Msgs<T>& a, const Msgs<T>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(*a[i] == *b[i]) << what << " #" << i;
}

template <typename T>
std::size_t count_different(const Msgs<T>& a, const Msgs<T>& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) n += !(*a[i] == *b[i]);
  return n;
}

TEST_F(SimComponentTest, SameSeedGivesBitIdenticalMessagesOtherSeedsDiffer) {
  const auto a = run(small_sim(7));
  const auto b = run(small_sim(7));
  expect_identical(a->color, b->color, "colour");
  expect_identical(a->depth, b->depth, "depth");
  expect_identical(a->info, b->info, "camera info");
  expect_identical(a->instance, b->instance, "instance image");
  expect_identical(a->pose, b->pose, "true pose");
  expect_identical(a->lidar, b->lidar, "lidar");
  expect_identical(a->imu, b->imu, "imu");
  expect_identical(a->tf_static, b->tf_static, "tf_static");
  expect_identical(a->clock, b->clock, "clock");

  const auto c = run(small_sim(8));
  EXPECT_EQ(count_different(a->color, c->color), kFrames);
  EXPECT_EQ(count_different(a->depth, c->depth), kFrames);
  EXPECT_EQ(count_different(a->instance, c->instance), kFrames);  // another field
  EXPECT_EQ(count_different(a->lidar, c->lidar), kSweeps);
  EXPECT_EQ(count_different(a->imu, c->imu), kImu);
  EXPECT_GT(count_different(a->pose, c->pose), 0u);  // another wobble (frame 0 is at the start pose)
}

TEST_F(SimComponentTest, TfStaticReachesALateSubscriberAndPacingFollowsWallTime) {
  auto params = small_sim(5);
  for (auto& [name, value] : params) {
    if (name == "free_running") value = false;
    if (name == "duration_s") value = 0.2;
  }
  Container c(container_options());
  ComponentOptions so;
  so.name = "simulator";
  so.parameters = params;
  const auto t0 = std::chrono::steady_clock::now();
  auto& sim = c.add(kClass, so);
  c.start();
  ASSERT_TRUE(Container::wait_for([&] { return finished(sim); }, std::chrono::seconds(60)));
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(wall_s, 0.1 + 0.2);  // start delay + 0.2 s of sim time at real time
  EXPECT_EQ(c.clock().now(), 200'000'000);  // the graph runs on the simulator's /clock

  auto rec = std::make_shared<Recorded>();
  c.add_factory([rec](const ComponentContext& ctx) { return std::make_unique<Sink>(ctx, rec, true); },
                ComponentOptions{"late_sink", "/", {}, {}, {}, {}, false});
  ASSERT_TRUE(Container::wait_for([&] { return rec->size(rec->tf_static) == 1; }, std::chrono::seconds(10)));
  EXPECT_EQ(rec->tf_static.front()->transforms().size(), 3u);
  c.shutdown(false);
}

/// Acknowledges each colour frame on /ack, and records whether sim time (the graph's clock, driven by the
/// simulator's /clock) was ever ahead of the frame being handled: with lockstep the simulator waits for the
/// acknowledgement, so it cannot have moved on.
class Acker : public cornfusion::runtime::Component {
 public:
  explicit Acker(const ComponentContext& ctx) : Component(ctx) {
    ack_ = publisher<std_msgs::msg::Header>("/ack", Qos::reliable());
    Qos q = Qos::sensor_data();
    q.depth = 1000;
    subscribe<sensor_msgs::msg::Image>("/camera/color/image_raw", q, [this](std::shared_ptr<const sensor_msgs::msg::Image> m) {
      const int64_t t = cornfusion::common::to_nanoseconds(m->header().stamp());
      if (now() > t) ++clock_ahead_;
      std_msgs::msg::Header h;
      h.stamp(m->header().stamp());
      ack_.publish(std::move(h));
      ++frames_;
    });
  }
  std::atomic<int> frames_{0}, clock_ahead_{0};

 private:
  cornfusion::runtime::Publisher<std_msgs::msg::Header> ack_;
};

void set(ParamValues& p, const std::string& name, cornfusion::runtime::ParamValue v) {
  for (auto& [n, value] : p) {
    if (n == name) {
      value = std::move(v);
      return;
    }
  }
  p.emplace_back(name, std::move(v));
}

TEST_F(SimComponentTest, LockstepWaitsForEachFrameToBeAcknowledged) {
  auto params = small_sim(3);
  set(params, "lockstep_topic", std::string("/ack"));
  Container c(container_options());
  ComponentOptions ao;
  ao.name = "acker";
  auto& acker = static_cast<Acker&>(c.add_factory([](const ComponentContext& ctx) { return std::make_unique<Acker>(ctx); }, ao));
  ComponentOptions so;
  so.name = "simulator";
  so.parameters = params;
  auto& sim = c.add(kClass, so);
  EXPECT_EQ(sim.counters().at("scenario_end_ms"), 300u);
  c.start();
  ASSERT_TRUE(Container::wait_for([&] { return finished(sim); }, std::chrono::seconds(60)));
  ASSERT_TRUE(Container::wait_for([&] { return acker.frames_.load() == static_cast<int>(kFrames); }, std::chrono::seconds(10)));
  EXPECT_EQ(acker.clock_ahead_.load(), 0) << "the simulator moved on before a frame was acknowledged";
  EXPECT_EQ(sim.counters().count("lockstep_timeouts"), 0u);
  c.shutdown(false);
}

TEST_F(SimComponentTest, LockstepTimesOutWhenNobodyAcknowledges) {
  auto params = small_sim(3);
  set(params, "lockstep_topic", std::string("/nobody"));
  set(params, "lockstep_timeout_s", 0.02);
  Container c(container_options());
  ComponentOptions so;
  so.name = "simulator";
  so.parameters = params;
  auto& sim = c.add(kClass, so);
  c.start();
  ASSERT_TRUE(Container::wait_for([&] { return finished(sim); }, std::chrono::seconds(60)));
  EXPECT_EQ(sim.counters().at("lockstep_timeouts"), kFrames);  // every frame waited, then went on
  c.shutdown(false);
}

TEST_F(SimComponentTest, LockstepNeedsFreeRunning) {
  auto params = small_sim(3);
  set(params, "lockstep_topic", std::string("/ack"));
  set(params, "free_running", false);
  Container c(container_options());
  ComponentOptions so;
  so.name = "simulator";
  so.parameters = params;
  EXPECT_THROW(c.add(kClass, so), std::exception);
}

}  // namespace
