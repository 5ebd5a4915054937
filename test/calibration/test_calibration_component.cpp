// CalibrationPublisher in a container: /tf_static from the shipped extrinsics (to a late subscriber too),
// camera info with every image's header, size mismatches counted, bad files refused at construction.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace {

using cornfusion::runtime::Component;
using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ComponentOptions;
using cornfusion::runtime::Container;
using cornfusion::runtime::ContainerOptions;
using cornfusion::runtime::ParamValues;
using cornfusion::runtime::Qos;

constexpr const char* kClass = "cornfusion::calibration::CalibrationPublisher";
const std::string kSource = CORNFUSION_SOURCE_DIR;

class Probe : public Component {
 public:
  explicit Probe(const ComponentContext& ctx) : Component(ctx) {
    images_ = publisher<sensor_msgs::msg::Image>("/camera/color/image_raw", Qos::sensor_data());
    subscribe<tf2_msgs::msg::TFMessage>("/tf_static", Qos::latched(), [this](std::shared_ptr<const tf2_msgs::msg::TFMessage> m) {
      std::lock_guard<std::mutex> l(mutex_);
      tf_.push_back(m);
    });
    subscribe<sensor_msgs::msg::CameraInfo>("/camera/color/camera_info", Qos::sensor_data(),
                                            [this](std::shared_ptr<const sensor_msgs::msg::CameraInfo> m) {
                                              std::lock_guard<std::mutex> l(mutex_);
                                              info_.push_back(m);
                                            });
  }
  void image(uint32_t w, uint32_t h, int64_t stamp_ns) {
    sensor_msgs::msg::Image img;
    img.width(w);
    img.height(h);
    img.encoding("rgb8");
    img.step(3 * w);
    img.data().resize(static_cast<std::size_t>(3) * w * h);
    img.header().stamp(cornfusion::common::from_nanoseconds(stamp_ns));
    img.header().frame_id("camera_color_optical_frame");
    images_.publish(std::move(img));
  }
  std::size_t tf_count() {
    std::lock_guard<std::mutex> l(mutex_);
    return tf_.size();
  }
  std::size_t info_count() {
    std::lock_guard<std::mutex> l(mutex_);
    return info_.size();
  }
  std::mutex mutex_;
  std::vector<std::shared_ptr<const tf2_msgs::msg::TFMessage>> tf_;
  std::vector<std::shared_ptr<const sensor_msgs::msg::CameraInfo>> info_;

 private:
  cornfusion::runtime::Publisher<sensor_msgs::msg::Image> images_;
};

class CalibrationComponentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void SetUp() override { ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr); }
  static ContainerOptions options() {
    ContainerOptions o;
    o.dds.enabled = false;
    o.diagnostics_period_s = 0.0;
    return o;
  }
  static ComponentOptions calibration(const std::string& extrinsics, const std::string& camera) {
    ComponentOptions c;
    c.name = "calibration";
    c.parameters = ParamValues{{"extrinsics_file", extrinsics}, {"camera_info_file", camera}};
    return c;
  }
};

TEST_F(CalibrationComponentTest, PublishesTfStaticAndCameraInfoPerImage) {
  Container c(options());
  auto& calib = c.add(kClass, calibration(kSource + "/config/calibration/rig_extrinsics.yaml",
                                          kSource + "/config/calibration/d435_color_640x480.yaml"));
  ComponentOptions po;
  po.name = "probe";  // joins after the publisher: /tf_static is latched
  auto& probe = static_cast<Probe&>(c.add_factory([](const ComponentContext& ctx) { return std::make_unique<Probe>(ctx); }, po));
  c.start();
  ASSERT_TRUE(Container::wait_for([&] { return probe.tf_count() == 1; }, std::chrono::seconds(10)));
  {
    std::lock_guard<std::mutex> l(probe.mutex_);
    const auto& t = probe.tf_.front()->transforms();
    ASSERT_EQ(t.size(), 3u);
    EXPECT_EQ(t[1].header().frame_id(), "base_link");
    EXPECT_EQ(t[1].child_frame_id(), "camera_color_optical_frame");
    EXPECT_DOUBLE_EQ(t[1].transform().translation().y(), 0.015);
  }
  probe.image(640, 480, 1'000'000);
  probe.image(320, 240, 2'000'000);  // not the calibrated size: counted, no info
  probe.image(640, 480, 3'000'000);
  ASSERT_TRUE(Container::wait_for([&] { return probe.info_count() == 2 && calib.counters().count("size_mismatch") == 1; },
                                  std::chrono::seconds(10)));
  std::lock_guard<std::mutex> l(probe.mutex_);
  EXPECT_EQ(cornfusion::common::to_nanoseconds(probe.info_[0]->header().stamp()), 1'000'000);
  EXPECT_EQ(cornfusion::common::to_nanoseconds(probe.info_[1]->header().stamp()), 3'000'000);
  EXPECT_EQ(probe.info_[1]->header().frame_id(), "camera_color_optical_frame");
  EXPECT_NEAR(probe.info_[0]->k()[0], 462.13868987296451, 1e-9);
  EXPECT_EQ(probe.info_[0]->distortion_model(), "plumb_bob");
}

TEST_F(CalibrationComponentTest, ABadFileStopsConstructionWithItsLine) {
  const auto p = std::filesystem::temp_directory_path() / "cornfusion_bad_extrinsics.yaml";
  std::ofstream(p) << "transforms:\n  - parent: a\n    child: b\n    translation: [0, 0, 0]\n    rotation: [0, 0, 1, 1]\n";
  Container c(options());
  try {
    c.add(kClass, calibration(p.string(), ""));
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(p.string() + ":5:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not a unit quaternion"), std::string::npos) << e.what();
  }
  std::filesystem::remove(p);
}

}  // namespace
