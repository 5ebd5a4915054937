// The three components (loaded from libcornfusion_leaf_postprocess_components.so by class name) in a
// container without DDS, chained MaskPostprocess -> LeafMerge -> OverlapCheck: a frame with two leaves
// overlapping in the image at different depths comes out split; bad inputs (wrong depth encoding, zero
// focal length, depth of another size, empty instance arrays, unpaired stamps) are counted and the
// components keep running.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "corn_msgs/msg/InstanceArray.h"
#include "cornfusion/common/camera_info.hpp"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/instances.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "fixtures.hpp"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"

namespace {

namespace lp = cornfusion::leaf_postprocess;
using cornfusion::runtime::Component;
using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ComponentOptions;
using cornfusion::runtime::Container;
using cornfusion::runtime::ContainerOptions;
using cornfusion::runtime::ParamValues;
using cornfusion::runtime::Qos;
using InstancesMsg = corn_msgs::msg::InstanceArray;

/// Publishes what a test hands it: instances, depth, camera info.
class Feeder : public Component {
 public:
  explicit Feeder(const ComponentContext& ctx) : Component(ctx) {
    instances = publisher<InstancesMsg>("/segmentation/instances", Qos::reliable());
    depth = publisher<sensor_msgs::msg::Image>("/camera/aligned_depth_to_color/image_raw", Qos::sensor_data());
    info = publisher<sensor_msgs::msg::CameraInfo>("/camera/color/camera_info", Qos::sensor_data());
  }
  cornfusion::runtime::Publisher<InstancesMsg> instances;
  cornfusion::runtime::Publisher<sensor_msgs::msg::Image> depth;
  cornfusion::runtime::Publisher<sensor_msgs::msg::CameraInfo> info;
};

/// Records /leaves/checked.
class Sink : public Component {
 public:
  explicit Sink(const ComponentContext& ctx) : Component(ctx) {
    Qos q = Qos::reliable();
    q.depth = 1000;
    subscribe<InstancesMsg>("/leaves/checked", q, [this](std::shared_ptr<const InstancesMsg> m) {
      std::lock_guard<std::mutex> lock(mutex_);
      got_.push_back(std::move(m));
    });
  }
  std::vector<std::shared_ptr<const InstancesMsg>> got() {
    std::lock_guard<std::mutex> lock(mutex_);
    return got_;
  }

 private:
  std::mutex mutex_;
  std::vector<std::shared_ptr<const InstancesMsg>> got_;
};

std_msgs::msg::Header header(int64_t t_ns) {
  std_msgs::msg::Header h;
  h.stamp(cornfusion::common::from_nanoseconds(t_ns));
  h.frame_id("camera_color_optical_frame");
  return h;
}

/// Leaf A (ids 1, 2) at 0.6 m and leaf B (id 5) at 0.9 m beside it; soil at 2 m.
struct Frame {
  lp::test::InstanceSet instances;
  lp::DepthFrame depth;
};

Frame frame() {
  Frame f;
  f.depth = lp::test::flat_depth(2.0);
  lp::test::paint_depth(f.depth, lp::test::rect(100, 100, 88, 40), 0.60);
  lp::test::paint_depth(f.depth, lp::test::rect(196, 100, 40, 40), 0.90);
  f.instances = lp::test::set_of({lp::test::instance(1, {lp::test::rect(100, 100, 38, 40)}),
                                  lp::test::instance(2, {lp::test::rect(146, 100, 42, 40)}),
                                  lp::test::instance(5, {lp::test::rect(196, 100, 40, 40)})});
  return f;
}

sensor_msgs::msg::CameraInfo info_msg(const lp::DepthFrame& d, int64_t t, double fx) {
  cornfusion::common::CameraIntrinsics k;
  k.width = static_cast<uint32_t>(d.depth_mm.cols);
  k.height = static_cast<uint32_t>(d.depth_mm.rows);
  k.fx_px = fx;
  k.fy_px = fx;
  k.cx_px = d.cx_px;
  k.cy_px = d.cy_px;
  auto m = cornfusion::common::to_camera_info(k, header(t));
  m.k()[0] = fx;  // to_camera_info may validate nothing: make sure a zero reaches the stage
  return m;
}

class LeafPostprocessComponentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void SetUp() override {
    for (const char* c : {"cornfusion::leaf_postprocess::MaskPostprocess", "cornfusion::leaf_postprocess::LeafMerge",
                          "cornfusion::leaf_postprocess::OverlapCheck"}) {
      ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(c), nullptr) << c << " not loaded";
    }
    ContainerOptions o;
    o.dds.enabled = false;
    o.diagnostics_period_s = 0.0;
    container_ = std::make_unique<Container>(o);
    feeder_ = &container_->add<Feeder>(ComponentOptions{"feeder", "/", {}, {}, {}, {}, false});
    sink_ = &container_->add<Sink>(ComponentOptions{"sink", "/", {}, {}, {}, {}, false});
    ComponentOptions m;
    m.name = "mask";
    mask_ = &container_->add("cornfusion::leaf_postprocess::MaskPostprocess", m);
    ComponentOptions g;
    g.name = "merge";
    g.parameters = merge_parameters();
    merge_ = &container_->add("cornfusion::leaf_postprocess::LeafMerge", g);
    ComponentOptions c;
    c.name = "check";
    check_ = &container_->add("cornfusion::leaf_postprocess::OverlapCheck", c);
    container_->start();
  }
  void TearDown() override { container_->shutdown(false); }
  /// Pixel radius without the depth gate (the paper): only OverlapCheck reads depth.
  virtual ParamValues merge_parameters() const {
    return {{"radius_px", 10.0}, {"max_depth_step_m", 0.0}, {"max_gap_depth_step_m", 0.0}, {"require_contact_depth", false}};
  }

  void publish(const Frame& f, int64_t t, const std::string& depth_encoding = "16UC1", double fx = 600.0) {
    cv::Mat d = f.depth.depth_mm;
    if (depth_encoding == "32FC1") d.convertTo(d, CV_32FC1, 1e-3);
    feeder_->depth.publish(cornfusion::common::from_mat(d, depth_encoding, header(t)));
    feeder_->info.publish(info_msg(f.depth, t, fx));
    feeder_->instances.publish(cornfusion::common::to_msg(f.instances, header(t)));
  }
  static uint64_t counter(const Component& c, const std::string& name) {
    const auto m = c.counters();
    return m.count(name) ? m.at(name) : 0;
  }
  bool wait(const Component& c, const std::string& name, uint64_t n) {
    return Container::wait_for([&] { return counter(c, name) >= n; }, std::chrono::seconds(20));
  }

  std::unique_ptr<Container> container_;
  Feeder* feeder_ = nullptr;
  Sink* sink_ = nullptr;
  Component* mask_ = nullptr;
  Component* merge_ = nullptr;
  Component* check_ = nullptr;
};

TEST_F(LeafPostprocessComponentTest, ChainSplitsTwoLeavesAtDifferentDepths) {
  publish(frame(), 1'000'000'000);
  ASSERT_TRUE(Container::wait_for([&] { return sink_->got().size() == 1; }, std::chrono::seconds(20)));
  const auto out = cornfusion::common::from_msg(*sink_->got().front());
  EXPECT_EQ(cornfusion::common::to_nanoseconds(sink_->got().front()->header().stamp()), 1'000'000'000);
  ASSERT_EQ(out.instances.size(), 2u);
  EXPECT_EQ(out.instances[0].fragment_ids, (std::vector<uint32_t>{1, 2}));
  EXPECT_EQ(out.instances[1].fragment_ids, (std::vector<uint32_t>{5}));
  EXPECT_EQ(counter(*merge_, "merged_leaves"), 1u);
  EXPECT_EQ(counter(*check_, "split_leaves"), 1u);
}

TEST_F(LeafPostprocessComponentTest, BadInputsAreCountedAndTheStagesKeepRunning) {
  publish(frame(), 1'000'000'000, "32FC1");  // wrong depth encoding
  ASSERT_TRUE(wait(*check_, "error_wrong_depth_encoding", 1));
  publish(frame(), 2'000'000'000, "16UC1", 0.0);  // zero focal length
  ASSERT_TRUE(wait(*check_, "malformed_bad_intrinsics", 1));
  Frame small = frame();
  small.depth = lp::test::flat_depth(0.6, 320, 240);
  publish(small, 3'000'000'000);  // depth of another size than the instances' image
  ASSERT_TRUE(wait(*check_, "error_image_size_mismatch", 1));
  Frame empty = frame();
  empty.instances.instances.clear();
  publish(empty, 4'000'000'000);  // nothing seen: published as is, counted
  ASSERT_TRUE(wait(*check_, "empty_input", 1));
  EXPECT_EQ(counter(*mask_, "empty_input"), 1u);
  // Depth without its instances, then a full frame: the lone depth is dropped as unmatched.
  feeder_->depth.publish(cornfusion::common::from_mat(frame().depth.depth_mm, "16UC1", header(5'000'000'000)));
  publish(frame(), 6'000'000'000);
  ASSERT_TRUE(wait(*check_, "dropped_unmatched_depth", 1));
  ASSERT_TRUE(Container::wait_for([&] { return sink_->got().size() == 2; }, std::chrono::seconds(20)));
  EXPECT_TRUE(sink_->got()[0]->instances().empty());
  EXPECT_EQ(sink_->got()[1]->instances().size(), 2u);
}

/// LeafMerge with the metric radius (600 px x 1 cm / 0.6 m = 10 px): it pairs depth and camera info too.
class LeafPostprocessMetricComponentTest : public LeafPostprocessComponentTest {
 protected:
  ParamValues merge_parameters() const override {
    return {{"radius_m", 0.01}, {"max_depth_step_m", 0.0}, {"max_gap_depth_step_m", 0.0}, {"require_contact_depth", false}};
  }
};

/// LeafMerge with its depth rules (the defaults: depth gate, gap rule, depth at the contact): it pairs depth too,
/// the leaf 30 cm behind is never linked, the near leaf's fragments (their gap at leaf depth) are.
class LeafPostprocessDepthGateComponentTest : public LeafPostprocessComponentTest {
 protected:
  ParamValues merge_parameters() const override { return {{"radius_px", 10.0}}; }
};

TEST_F(LeafPostprocessDepthGateComponentTest, TheGateRefusesTheLinkAcrossTheDepthStep) {
  publish(frame(), 1'000'000'000);
  ASSERT_TRUE(Container::wait_for([&] { return sink_->got().size() == 1; }, std::chrono::seconds(20)));
  const auto out = cornfusion::common::from_msg(*sink_->got().front());
  ASSERT_EQ(out.instances.size(), 2u);
  EXPECT_EQ(out.instances[0].fragment_ids, (std::vector<uint32_t>{1, 2}));  // the near leaf's fragments merge
  EXPECT_EQ(out.instances[1].id, 5u);                                       // the far leaf stays itself
  EXPECT_EQ(counter(*merge_, "merged_leaves"), 1u);
  EXPECT_GE(counter(*merge_, "links_refused_by_depth"), 1u);
  EXPECT_EQ(counter(*check_, "split_leaves"), 0u);  // nothing left for the overlap check to split
}

TEST_F(LeafPostprocessMetricComponentTest, MetricMergeSplitsAndCountsItsOwnDepthErrors) {
  Frame small = frame();
  small.depth = lp::test::flat_depth(0.6, 320, 240);
  publish(small, 1'000'000'000);
  ASSERT_TRUE(wait(*merge_, "error_image_size_mismatch", 1));
  publish(frame(), 2'000'000'000);
  ASSERT_TRUE(Container::wait_for([&] { return sink_->got().size() == 1; }, std::chrono::seconds(20)));
  EXPECT_EQ(sink_->got().front()->instances().size(), 2u);
  EXPECT_EQ(counter(*merge_, "merged_leaves"), 1u);
  EXPECT_EQ(counter(*merge_, "fragments_without_depth"), 0u);
  EXPECT_GE(counter(*check_, "dropped_unmatched_depth"), 1u);  // the bad frame's depth never met its instances
}

}  // namespace
