// The Segmenter component (cornfusion::segmentation::Segmenter, loaded from its library by class name) in a
// container without DDS: the oracle backend pairs its three inputs by stamp and counts what it drops; bad
// frames are counted and the component goes on; the yolov8_onnx backend on bus.jpg with the COCO test class
// map; start-up errors name the parameter.
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "corn_msgs/msg/InstanceArray.h"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/instances.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "sensor_msgs/msg/Image.h"

namespace {

using cornfusion::runtime::Component;
using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ComponentOptions;
using cornfusion::runtime::Container;
using cornfusion::runtime::ContainerOptions;
using cornfusion::runtime::ParamValues;
using cornfusion::runtime::Qos;
using Image = sensor_msgs::msg::Image;
using Instances = corn_msgs::msg::InstanceArray;

constexpr const char* kClass = "cornfusion::segmentation::Segmenter";
const std::string kData = CORNFUSION_YOLO_DATA_DIR;
const std::string kModel = kData + "/yolov8n-seg-coco-320.onnx";
const std::string kCocoMap = std::string(CORNFUSION_SOURCE_DIR) + "/config/segmentation/coco_test.yaml";

/// Publishes what the test hands it; records /segmentation/instances.
class Harness : public Component {
 public:
  explicit Harness(const ComponentContext& ctx) : Component(ctx) {
    Qos q = Qos::sensor_data();
    q.depth = 100;
    color_ = publisher<Image>("/camera/color/image_raw", q);
    ids_ = publisher<Image>("/ground_truth/instance_image", q);
    cls_ = publisher<Image>("/ground_truth/class_image", q);
    subscribe<Instances>("/segmentation/instances", q, [this](std::shared_ptr<const Instances> m) {
      std::lock_guard<std::mutex> lock(mutex_);
      got_.push_back(std::move(m));
    });
  }
  void color(Image m) { color_.publish(std::move(m)); }
  void ids(Image m) { ids_.publish(std::move(m)); }
  void cls(Image m) { cls_.publish(std::move(m)); }
  std::vector<std::shared_ptr<const Instances>> got() {
    std::lock_guard<std::mutex> lock(mutex_);
    return got_;
  }

 private:
  cornfusion::runtime::Publisher<Image> color_, ids_, cls_;
  std::mutex mutex_;
  std::vector<std::shared_ptr<const Instances>> got_;
};

ContainerOptions options() {
  ContainerOptions o;
  o.dds.enabled = false;
  o.diagnostics_period_s = 0.0;
  return o;
}

std_msgs::msg::Header header(int64_t stamp_ns) {
  std_msgs::msg::Header h;
  h.stamp(cornfusion::common::from_nanoseconds(stamp_ns));
  h.frame_id("camera_color_optical_frame");
  return h;
}

/// A 64 x 48 truth frame: one leaf (id 10) and one stalk (id 20).
struct Truth {
  cv::Mat ids = cv::Mat(48, 64, CV_32SC1, cv::Scalar(1));
  cv::Mat cls = cv::Mat(48, 64, CV_8UC1, cv::Scalar(0));
  cv::Mat rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(90, 70, 50));
  Truth() {
    ids(cv::Rect(5, 5, 20, 15)).setTo(10);
    cls(cv::Rect(5, 5, 20, 15)).setTo(1);
    ids(cv::Rect(40, 2, 5, 40)).setTo(20);
    cls(cv::Rect(40, 2, 5, 40)).setTo(2);
  }
};

class SegmenterComponentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void SetUp() override {
    ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr)
        << "libcornfusion_segmentation_components.so not found in " << CORNFUSION_BINARY_DIR << "/lib/components";
  }

  /// A container with the harness and a Segmenter with `params`, started.
  void start(ParamValues params) {
    c_ = std::make_unique<Container>(options());
    harness_ = static_cast<Harness*>(&c_->add_factory(
        [](const ComponentContext& ctx) { return std::make_unique<Harness>(ctx); },
        ComponentOptions{"harness", "/", {}, {}, {}, {}, false}));
    ComponentOptions so;
    so.name = "segmenter";
    so.parameters = std::move(params);
    seg_ = &c_->add(kClass, so);
    c_->start();
  }
  void TearDown() override {
    if (c_) c_->shutdown(true);
  }
  uint64_t counter(const std::string& name) const {
    const auto c = seg_->counters();
    return c.count(name) ? c.at(name) : 0;
  }
  bool wait_counter(const std::string& name, uint64_t n) {
    return Container::wait_for([&] { return counter(name) >= n; }, std::chrono::seconds(30));
  }

  std::unique_ptr<Container> c_;
  Harness* harness_ = nullptr;
  Component* seg_ = nullptr;
};

ParamValues oracle_params() {
  return ParamValues{{"backend", std::string("oracle")}, {"boundary_jitter_px", 0.0}, {"miss_probability", 0.0},
                     {"small_miss_probability", 0.0}, {"class_confusion_probability", 0.0}, {"min_area_px", 0.0}};
}

TEST_F(SegmenterComponentTest, OraclePairsItsInputsByStampAndCountsDrops) {
  start(oracle_params());
  const Truth t;
  using cornfusion::common::from_mat;
  // Frame 1 complete (class image first), frame 2 without its class image, frame 3 complete.
  harness_->cls(from_mat(t.cls, "mono8", header(1000)));
  harness_->color(from_mat(t.rgb, "rgb8", header(1000)));
  harness_->ids(from_mat(t.ids, "32SC1", header(1000)));
  harness_->color(from_mat(t.rgb, "rgb8", header(2000)));
  harness_->ids(from_mat(t.ids, "32SC1", header(2000)));
  harness_->ids(from_mat(t.ids, "32SC1", header(3000)));
  harness_->color(from_mat(t.rgb, "rgb8", header(3000)));
  harness_->cls(from_mat(t.cls, "mono8", header(3000)));
  ASSERT_TRUE(wait_counter("frames_out", 2));
  // A late image of the given-up frame 2.
  harness_->cls(from_mat(t.cls, "mono8", header(2000)));
  ASSERT_TRUE(wait_counter("late_dropped", 1));
  ASSERT_TRUE(Container::wait_for([&] { return harness_->got().size() == 2; }, std::chrono::seconds(10)));
  const auto got = harness_->got();
  EXPECT_EQ(cornfusion::common::to_nanoseconds(got[0]->header().stamp()), 1000);
  EXPECT_EQ(cornfusion::common::to_nanoseconds(got[1]->header().stamp()), 3000);
  EXPECT_EQ(got[0]->header().frame_id(), "camera_color_optical_frame");
  EXPECT_EQ(counter("unpaired_dropped"), 1u);
  EXPECT_EQ(counter("frames_out"), 2u);
  const auto set = cornfusion::common::from_msg(*got[0]);
  EXPECT_EQ(set.source, "oracle");
  ASSERT_EQ(set.instances.size(), 2u);
  EXPECT_EQ(set.instances[0].object_class, cornfusion::common::ObjectClass::kLeaf);
  EXPECT_EQ(set.instances[0].id / 256u, 10u);  // the truth id
  EXPECT_EQ(set.instances[0].box, cv::Rect(5, 5, 20, 15));
  EXPECT_EQ(set.instances[1].object_class, cornfusion::common::ObjectClass::kStalk);
  EXPECT_EQ(set.instances[1].id / 256u, 20u);
  EXPECT_EQ(set.instances[1].mask.size(), cv::Size(5, 40));
}

TEST_F(SegmenterComponentTest, OracleBoundsItsPairingBuffer) {
  auto p = oracle_params();
  p.emplace_back("pair_queue_frames", int64_t{3});
  start(p);
  const Truth t;
  for (int k = 1; k <= 5; ++k) harness_->color(cornfusion::common::from_mat(t.rgb, "rgb8", header(k * 1000)));
  ASSERT_TRUE(wait_counter("unpaired_dropped", 2));  // 5 waiting stamps, 3 kept
  EXPECT_EQ(counter("frames_out"), 0u);
}

TEST_F(SegmenterComponentTest, OracleCountsBadFramesAndGoesOn) {
  start(oracle_params());
  const Truth t;
  using cornfusion::common::from_mat;
  int64_t stamp = 0;
  const auto frame = [&](const Image& color, const Image& ids, const Image& cls) {
    stamp += 1000;
    Image a = color, b = ids, c = cls;
    a.header(header(stamp));
    b.header(header(stamp));
    c.header(header(stamp));
    harness_->color(a);
    harness_->ids(b);
    harness_->cls(c);
    // One frame at a time: the subscriptions' keep-last queues are short (sensor data QoS).
    EXPECT_TRUE(wait_counter("frames_in", static_cast<uint64_t>(stamp / 1000)));
  };
  const Image rgb = from_mat(t.rgb, "rgb8", header(0));
  const Image ids = from_mat(t.ids, "32SC1", header(0));
  const Image cls = from_mat(t.cls, "mono8", header(0));
  cv::Mat bgr;
  cv::cvtColor(t.rgb, bgr, cv::COLOR_RGB2BGR);
  frame(from_mat(bgr, "bgr8", header(0)), ids, cls);                        // wrong colour encoding
  frame(rgb, from_mat(t.cls, "mono8", header(0)), cls);                     // instance image in mono8
  frame(rgb, ids, from_mat(cv::Mat(24, 32, CV_8UC1, cv::Scalar(0)), "mono8", header(0)));  // size mismatch
  Image empty = rgb;
  empty.width(0);
  empty.height(0);
  empty.data().clear();
  frame(empty, ids, cls);                                                   // empty image
  Image truncated = ids;
  truncated.data().resize(100);
  frame(rgb, truncated, cls);                                               // data shorter than promised
  frame(rgb, ids, cls);                                                     // and a good one
  ASSERT_TRUE(wait_counter("frames_out", 1));
  EXPECT_EQ(counter("bad_input_wrong_image_type"), 2u);
  EXPECT_EQ(counter("bad_input_size_mismatch"), 1u);
  EXPECT_EQ(counter("bad_input_zero_size"), 1u);
  EXPECT_EQ(counter("bad_input_truncated_data"), 1u);
  EXPECT_EQ(counter("frames_in"), 6u);
  EXPECT_EQ(counter("frames_out"), 1u);
}

TEST_F(SegmenterComponentTest, YoloFindsABusAsLeafAndThreePersonsAsStalksOnBusJpg) {
  if (!std::ifstream(kModel).good()) GTEST_SKIP() << "no " << kModel << " (shared test data): skipped";
  start(ParamValues{{"backend", std::string("yolov8_onnx")}, {"model_path", kModel}, {"class_map_file", kCocoMap}});
  cv::Mat bgr = cv::imread(kData + "/bus.jpg", cv::IMREAD_COLOR);
  ASSERT_FALSE(bgr.empty());
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  harness_->color(cornfusion::common::from_mat(rgb, "rgb8", header(5000)));
  harness_->color(cornfusion::common::from_mat(bgr, "bgr8", header(6000)));  // the same picture, BGR
  harness_->color(cornfusion::common::from_mat(cv::Mat(48, 64, CV_8UC1, cv::Scalar(0)), "mono8", header(7000)));
  Image empty = cornfusion::common::from_mat(rgb, "rgb8", header(8000));
  empty.width(0);
  empty.data().clear();
  harness_->color(empty);
  ASSERT_TRUE(wait_counter("frames_in", 4));
  ASSERT_TRUE(Container::wait_for([&] { return harness_->got().size() == 2; }, std::chrono::seconds(30)));
  for (const auto& msg : harness_->got()) {
    const auto set = cornfusion::common::from_msg(*msg);
    EXPECT_EQ(set.image_width, 810);
    EXPECT_EQ(set.image_height, 1080);
    EXPECT_EQ(set.source, "yolov8_onnx");
    int leaves = 0, stalks = 0;
    for (const auto& in : set.instances) {
      leaves += in.object_class == cornfusion::common::ObjectClass::kLeaf;
      stalks += in.object_class == cornfusion::common::ObjectClass::kStalk;
      EXPECT_FALSE(in.contours.empty());
      EXPECT_EQ(in.mask.size(), in.box.size());
    }
    EXPECT_EQ(leaves, 1);   // the bus
    EXPECT_EQ(stalks, 3);   // the persons
  }
  // frames_in counts at the start of a callback: the last frame's rejection may still be under way.
  EXPECT_TRUE(wait_counter("bad_input_zero_size", 1));
  EXPECT_EQ(counter("bad_input_wrong_image_type"), 1u);
  EXPECT_EQ(counter("bad_input_zero_size"), 1u);
  EXPECT_GT(counter("forward_us"), 0u);
}

/// Records the oracle's output and the truth it came from.
class Recorder : public Component {
 public:
  explicit Recorder(const ComponentContext& ctx) : Component(ctx) {
    Qos q = Qos::sensor_data();
    q.depth = 100000;
    subscribe<Instances>("/segmentation/instances", q, [this](std::shared_ptr<const Instances> m) {
      std::lock_guard<std::mutex> lock(mutex_);
      instances_.push_back(std::move(m));
    });
    subscribe<Image>("/ground_truth/instance_image", q, [this](std::shared_ptr<const Image> m) {
      std::lock_guard<std::mutex> lock(mutex_);
      truth_[cornfusion::common::to_nanoseconds(m->header().stamp())] = std::move(m);
    });
  }
  std::vector<std::shared_ptr<const Instances>> instances() {
    std::lock_guard<std::mutex> lock(mutex_);
    return instances_;
  }
  std::shared_ptr<const Image> truth(int64_t stamp) {
    std::lock_guard<std::mutex> lock(mutex_);
    return truth_.count(stamp) ? truth_.at(stamp) : nullptr;
  }

 private:
  std::mutex mutex_;
  std::vector<std::shared_ptr<const Instances>> instances_;
  std::map<int64_t, std::shared_ptr<const Image>> truth_;
};

TEST_F(SegmenterComponentTest, OracleSegmentsTheSimulatorsFrames) {
  constexpr const char* kSim = "cornfusion::sim::FieldSimulator";
  if (!cornfusion::runtime::ComponentRegistry::instance().find(kSim)) GTEST_SKIP() << "no simulator component library";
  ContainerOptions o = options();
  o.use_sim_time = true;
  Container c(o);
  auto& rec = static_cast<Recorder&>(c.add_factory([](const ComponentContext& ctx) { return std::make_unique<Recorder>(ctx); },
                                                   ComponentOptions{"recorder", "/", {}, {}, {}, {}, false}));
  ComponentOptions so;
  so.name = "segmenter";
  so.parameters = oracle_params();  // no jitter, no misses, no confusion: every output pixel is its truth's
  Qos deep = Qos::sensor_data();
  deep.depth = 1000;
  for (const char* t : {"/camera/color/image_raw", "/ground_truth/instance_image", "/ground_truth/class_image"}) {
    so.qos_overrides[t] = deep;
  }
  auto& segmenter = c.add(kClass, so);
  ComponentOptions sim;
  sim.name = "simulator";
  // A small field and camera: 0.3 s of sim time = 10 camera frames.
  sim.parameters = ParamValues{{"seed", int64_t{3}}, {"free_running", true}, {"duration_s", 0.3}, {"start_delay_s", 0.1},
                               {"camera_width", int64_t{160}}, {"camera_height", int64_t{120}},
                               {"rows_per_side", int64_t{1}}, {"plants_per_row", int64_t{6}},
                               {"lidar_horizontal_resolution_deg", 1.0}};
  c.add(kSim, sim);
  c.start();
  ASSERT_TRUE(Container::wait_for([&] { return rec.instances().size() == 10; }, std::chrono::seconds(120)))
      << rec.instances().size() << " frames";
  c.shutdown(true);
  const auto counters = segmenter.counters();
  EXPECT_EQ(counters.count("unpaired_dropped"), 0u);
  std::size_t instances = 0;
  for (const auto& msg : rec.instances()) {
    const int64_t stamp = cornfusion::common::to_nanoseconds(msg->header().stamp());
    const auto truth_msg = rec.truth(stamp);
    ASSERT_NE(truth_msg, nullptr) << stamp;
    const cv::Mat truth = cornfusion::common::to_mat(*truth_msg);
    const auto set = cornfusion::common::from_msg(*msg);
    EXPECT_EQ(set.image_width, 160);
    instances += set.instances.size();
    for (const auto& in : set.instances) {
      // Every mask pixel lies on its truth instance (recovered from the id).
      const uint32_t truth_id = in.id / 256u;
      cv::Mat on_truth;
      cv::compare(truth(in.box), static_cast<double>(truth_id), on_truth, cv::CMP_EQ);
      EXPECT_EQ(cv::countNonZero(in.mask & ~on_truth), 0) << "frame " << stamp << " instance " << in.id;
      EXPECT_GT(cv::countNonZero(in.mask), 0);
    }
  }
  EXPECT_GT(instances, 10u);  // leaves and stalks in view in every frame
}

/// The message of what the container's add() throws for a Segmenter with `params`.
std::string start_error(ParamValues params) {
  Container c(options());
  ComponentOptions so;
  so.name = "segmenter";
  so.parameters = std::move(params);
  try {
    c.add(kClass, so);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST_F(SegmenterComponentTest, StartUpErrorsNameTheParameter) {
  const std::string yolo = "yolov8_onnx";
  EXPECT_NE(start_error({{"backend", yolo}, {"class_map_file", kCocoMap}}).find("model_path"), std::string::npos);
  EXPECT_NE(start_error({{"backend", yolo}, {"model_path", kModel}}).find("class_map_file"), std::string::npos);
  EXPECT_NE(start_error({{"backend", yolo}, {"model_path", std::string("no/such.onnx")}, {"class_map_file", kCocoMap}})
                .find("model_path"),
            std::string::npos);
  EXPECT_NE(start_error({{"backend", yolo}, {"model_path", kModel}, {"class_map_file", std::string("no/such.yaml")}})
                .find("class_map_file"),
            std::string::npos);
  EXPECT_NE(start_error({{"backend", std::string("mask_rcnn")}}).find("backend"), std::string::npos);
  if (std::ifstream(kModel).good()) {
    // A class map naming a class the model does not have.
    const std::string map = std::string(CORNFUSION_BINARY_DIR) + "/test_segmentation_corn_map.yaml";
    std::ofstream(map) << "classes: {leaf: leaf, stalk: stalk}\n";
    const std::string e = start_error({{"backend", yolo}, {"model_path", kModel}, {"class_map_file", map}});
    EXPECT_NE(e.find("class_map_file"), std::string::npos) << e;
    EXPECT_NE(e.find("'leaf'"), std::string::npos) << e;
  }
}

}  // namespace
