// The FusionSync component (loaded from its library by class name) in a container without DDS, fed by a
// test source and read by a sink: it republishes the nearest camera frame under the LiDAR stamp, the IMU
// slice as a table, a per-frame status; duplicates, backwards stamps and a missing camera are counted and
// flagged while the stage goes on. Wall clock (timeouts are clock time since a scan arrived).
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "corn_msgs/msg/InstanceArray.h"
#include "corn_msgs/msg/StageDiagnostics.h"
#include "cornfusion/common/camera_info.hpp"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"

namespace {

using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ComponentOptions;
using cornfusion::runtime::Container;
using cornfusion::runtime::ContainerOptions;
using cornfusion::runtime::Publisher;
using cornfusion::runtime::Qos;
namespace cc = cornfusion::common;

constexpr const char* kClass = "cornfusion::sync::FusionSync";
constexpr int64_t kT0 = 1'000'000'000'000;  // 1000 s
int64_t ms(int v) { return kT0 + int64_t{v} * 1'000'000; }

std_msgs::msg::Header header(int64_t t, const std::string& frame) {
  std_msgs::msg::Header h;
  h.stamp(cc::from_nanoseconds(t));
  h.frame_id(frame);
  return h;
}

/// Publishes the sensor topics FusionSync reads.
class Source : public cornfusion::runtime::Component {
 public:
  explicit Source(const ComponentContext& ctx) : Component(ctx) {
    lidar = publisher<sensor_msgs::msg::PointCloud2>("/lidar/points", Qos::sensor_data());
    depth = publisher<sensor_msgs::msg::Image>("/camera/aligned_depth_to_color/image_raw", Qos::sensor_data());
    info = publisher<sensor_msgs::msg::CameraInfo>("/camera/color/camera_info", Qos::sensor_data());
    instances = publisher<corn_msgs::msg::InstanceArray>("/leaves/checked", Qos::sensor_data());
    imu = publisher<sensor_msgs::msg::Imu>("/imu/data", Qos::sensor_data());
  }
  void camera(int t_ms) {
    const auto h = header(ms(t_ms), "camera_color_optical_frame");
    sensor_msgs::msg::Image d;
    d.header(h);
    d.width(4);
    d.height(2);
    d.encoding("16UC1");
    d.step(8);
    d.data(std::vector<uint8_t>(16, static_cast<uint8_t>(t_ms)));
    depth.publish(std::move(d));
    cc::CameraIntrinsics k;
    k.width = 4;
    k.height = 2;
    k.fx_px = k.fy_px = 2.0;
    k.cx_px = 2.0;
    k.cy_px = 1.0;
    info.publish(cc::to_camera_info(k, h));
    corn_msgs::msg::InstanceArray a;
    a.header(h);
    a.image_width(4);
    a.image_height(2);
    a.source("test");
    instances.publish(std::move(a));
  }
  void scan(int t_ms) { lidar.publish(cc::make_xyz_cloud(header(ms(t_ms), "lidar_link"), {{1.0f, 0.0f, 0.0f}})); }
  void imu_sample(int t_ms) {
    sensor_msgs::msg::Imu m;
    m.header(header(ms(t_ms), "imu_link"));
    m.angular_velocity().z(0.001 * t_ms);
    m.linear_acceleration().z(9.81);
    imu.publish(std::move(m));
  }

  Publisher<sensor_msgs::msg::PointCloud2> lidar;
  Publisher<sensor_msgs::msg::Image> depth;
  Publisher<sensor_msgs::msg::CameraInfo> info;
  Publisher<corn_msgs::msg::InstanceArray> instances;
  Publisher<sensor_msgs::msg::Imu> imu;
};

struct Recorded {
  std::mutex mutex;
  std::vector<std::shared_ptr<const sensor_msgs::msg::PointCloud2>> lidar, imu;
  std::vector<std::shared_ptr<const sensor_msgs::msg::Image>> depth;
  std::vector<std::shared_ptr<const sensor_msgs::msg::CameraInfo>> info;
  std::vector<std::shared_ptr<const corn_msgs::msg::InstanceArray>> instances;
  std::vector<std::shared_ptr<const corn_msgs::msg::StageDiagnostics>> status;
  std::size_t statuses() {
    std::lock_guard<std::mutex> lock(mutex);
    return status.size();
  }
};

class Sink : public cornfusion::runtime::Component {
 public:
  Sink(const ComponentContext& ctx, std::shared_ptr<Recorded> rec) : Component(ctx), rec_(std::move(rec)) {
    into("/fusion/sync/lidar/points", rec_->lidar);
    into("/fusion/sync/imu", rec_->imu);
    into("/fusion/sync/depth", rec_->depth);
    into("/fusion/sync/camera_info", rec_->info);
    into("/fusion/sync/instances", rec_->instances);
    into("/fusion/sync/status", rec_->status);
  }

 private:
  template <typename T>
  void into(const std::string& topic, std::vector<std::shared_ptr<const T>>& v) {
    Qos q = Qos::reliable();
    q.depth = 1000;
    subscribe<T>(topic, q, [this, &v](std::shared_ptr<const T> m) {
      std::lock_guard<std::mutex> lock(rec_->mutex);
      v.push_back(std::move(m));
    });
  }
  std::shared_ptr<Recorded> rec_;
};

uint64_t counter(const corn_msgs::msg::StageDiagnostics& s, const std::string& name, uint64_t missing = ~0ull) {
  for (const auto& c : s.counters()) {
    if (c.name() == name) return c.value();
  }
  return missing;
}

class SyncComponentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void SetUp() override {
    ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr)
        << "libcornfusion_sync_component.so not found in " << CORNFUSION_BINARY_DIR << "/lib/components";
    ContainerOptions o;
    o.dds.enabled = false;
    o.diagnostics_period_s = 0.0;
    c_ = std::make_unique<Container>(o);
    rec_ = std::make_shared<Recorded>();
    c_->add_factory([this](const ComponentContext& ctx) { return std::make_unique<Sink>(ctx, rec_); },
                    ComponentOptions{"sink", "/", {}, {}, {}, {}, false});
    ComponentOptions so;
    so.name = "sync";
    so.parameters = {{"camera_tolerance_s", 0.02}, {"timeout_s", 0.3}};
    sync_ = &c_->add(kClass, so);
    src_ = &c_->add<Source>(ComponentOptions{"source", "/", {}, {}, {}, {}, false});
    c_->start();
  }
  void TearDown() override { c_->shutdown(true); }

  /// Waits until the sink has `n` status messages and the sync has processed everything queued.
  bool wait_statuses(std::size_t n) {
    return Container::wait_for([&] { return rec_->statuses() >= n; }, std::chrono::seconds(10));
  }
  uint64_t sync_count(const std::string& name) {
    const auto c = sync_->counters();
    return c.count(name) ? c.at(name) : 0;
  }

  std::unique_ptr<Container> c_;
  std::shared_ptr<Recorded> rec_;
  cornfusion::runtime::Component* sync_ = nullptr;
  Source* src_ = nullptr;
};

TEST_F(SyncComponentTest, RepublishesTheNearestFrameUnderTheReferenceStamp) {
  for (int t = 0; t <= 250; t += 5) src_->imu_sample(t);
  for (int t : {0, 33, 66, 100, 133, 166, 200, 233}) src_->camera(t);
  src_->scan(95);
  src_->scan(195);
  ASSERT_TRUE(wait_statuses(2));
  std::lock_guard<std::mutex> lock(rec_->mutex);
  ASSERT_EQ(rec_->depth.size(), 2u);
  ASSERT_EQ(rec_->lidar.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const int64_t ref = ms(i == 0 ? 95 : 195);
    EXPECT_EQ(cc::to_nanoseconds(rec_->lidar[i]->header().stamp()), ref);
    EXPECT_EQ(cc::to_nanoseconds(rec_->depth[i]->header().stamp()), ref);
    EXPECT_EQ(cc::to_nanoseconds(rec_->info[i]->header().stamp()), ref);
    EXPECT_EQ(cc::to_nanoseconds(rec_->instances[i]->header().stamp()), ref);
    EXPECT_EQ(cc::to_nanoseconds(rec_->status[i]->header().stamp()), ref);
    EXPECT_EQ(cc::to_nanoseconds(rec_->imu[i]->header().stamp()), ref);
  }
  // 95 ms -> the frame at 100 ms (5 ms away); 195 ms -> 200 ms. The depth payload carries its frame's stamp.
  EXPECT_EQ(rec_->depth[0]->data()[0], 100);
  EXPECT_EQ(rec_->depth[1]->data()[0], 200);
  EXPECT_EQ(rec_->depth[0]->header().frame_id(), "camera_color_optical_frame");
  EXPECT_EQ(counter(*rec_->status[0], "camera_stamp_ns"), static_cast<uint64_t>(ms(100)));
  EXPECT_EQ(rec_->status[0]->message(), "no_previous");
  EXPECT_EQ(rec_->status[1]->message(), "");
  EXPECT_EQ(counter(*rec_->status[1], "flags"), 0u);
  EXPECT_EQ(counter(*rec_->status[1], "previous_stamp_ns"), static_cast<uint64_t>(ms(95)));
  // The IMU slice of the second frame: samples 95 .. 195 ms, as offsets from the reference.
  const cc::PointCloud2View imu(*rec_->imu[1]);
  ASSERT_EQ(imu.size(), 21u);
  EXPECT_EQ(rec_->imu[1]->header().frame_id(), "imu_link");
  EXPECT_NEAR(imu.value(imu.field("time_offset_s"), 0), -0.100, 1e-9);
  EXPECT_NEAR(imu.value(imu.field("time_offset_s"), 20), 0.0, 1e-9);
  EXPECT_NEAR(imu.value(imu.field("wz"), 0), 0.095, 1e-12);
  EXPECT_NEAR(imu.value(imu.field("az"), 3), 9.81, 1e-12);
  EXPECT_EQ(counter(*rec_->status[1], "imu_samples"), 21u);
}

TEST_F(SyncComponentTest, CountsDuplicatesAndBackwardsStampsAndGoesOn) {
  for (int t = 0; t <= 400; t += 5) src_->imu_sample(t);
  for (int t : {100, 200, 300}) src_->camera(t);
  src_->scan(100);
  src_->scan(100);  // duplicate
  ASSERT_TRUE(wait_statuses(1));
  src_->scan(50);   // backwards
  src_->scan(200);
  ASSERT_TRUE(wait_statuses(2));
  ASSERT_TRUE(Container::wait_for([&] { return sync_count("reference_out_of_order") == 1; }, std::chrono::seconds(5)));
  EXPECT_EQ(sync_count("reference_duplicate"), 1u);
  src_->camera(200);  // a camera frame again: its parts come after that stamp completed
  src_->scan(300);
  ASSERT_TRUE(wait_statuses(3));
  EXPECT_GE(sync_count("camera_part_late_part"), 3u);
  EXPECT_EQ(sync_count("frames_out"), 3u);
}

TEST_F(SyncComponentTest, MissingCameraTimesOutFlagged) {
  for (int t = 0; t <= 200; t += 5) src_->imu_sample(t);
  src_->scan(100);  // no camera frame at all
  ASSERT_TRUE(wait_statuses(1));  // after timeout_s (0.3 s of wall clock)
  std::lock_guard<std::mutex> lock(rec_->mutex);
  EXPECT_EQ(rec_->status[0]->message(), "camera_missing|timeout|no_previous");
  EXPECT_EQ(rec_->status[0]->level(), corn_msgs::msg::StageDiagnostics_Constants::WARN);
  EXPECT_TRUE(rec_->depth.empty());
  EXPECT_EQ(rec_->lidar.size(), 1u);
  EXPECT_EQ(counter(*rec_->status[0], "camera_stamp_ns"), ~0ull);
}

}  // namespace
