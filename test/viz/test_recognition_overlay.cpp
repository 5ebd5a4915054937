// The recognition overlay (recognition_overlay.hpp) and the OverlayPublisher component.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <vector>

#include <opencv2/core.hpp>

#include "corn_msgs/msg/CornFeatures.h"
#include "corn_msgs/msg/InstanceArray.h"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/instances.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "cornfusion/viz/recognition_overlay.hpp"
#include "sensor_msgs/msg/Image.h"

namespace {

using cornfusion::common::Instance;
using cornfusion::common::InstanceSet;
using cornfusion::common::ObjectClass;
using cornfusion::viz::OverlayLabel;
using cornfusion::viz::OverlayLayer;

constexpr int kW = 120, kH = 90;

InstanceSet one_leaf(cv::Rect r, uint32_t id) {
  InstanceSet s;
  s.image_width = kW;
  s.image_height = kH;
  Instance in;
  in.id = id;
  in.object_class = ObjectClass::kLeaf;
  in.box = r;
  const auto x0 = static_cast<float>(r.x), y0 = static_cast<float>(r.y);
  const auto x1 = static_cast<float>(r.x + r.width - 1), y1 = static_cast<float>(r.y + r.height - 1);
  in.contours = {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
  s.instances = {in};
  return s;
}

TEST(RecognitionOverlay, FillsInstancesOutlinesLaterLayersAndLabels) {
  const cv::Mat grey(kH, kW, CV_8UC3, cv::Scalar(100, 100, 100));
  const InstanceSet raw = one_leaf({20, 30, 30, 20}, 1), merged = one_leaf({60, 30, 30, 20}, 7);
  OverlayLayer filled{&raw, OverlayLayer::Style::kFilled, {}, ""};
  OverlayLayer outline{&merged, OverlayLayer::Style::kOutline, cv::Scalar(0, 255, 255), ""};
  std::size_t drawn = 0;
  const cv::Mat out = cornfusion::viz::recognition_overlay(grey, {filled, outline},
                                                           {OverlayLabel{7, "leaf 0.50 m"}, OverlayLabel{99, "none"}},
                                                           {}, &drawn);
  ASSERT_EQ(out.type(), CV_8UC3);
  EXPECT_EQ(drawn, 1u);  // id 99 is not in the last layer
  EXPECT_NE(out.at<cv::Vec3b>(40, 35), cv::Vec3b(100, 100, 100));  // inside the filled instance
  EXPECT_EQ(out.at<cv::Vec3b>(80, 5), cv::Vec3b(100, 100, 100));   // away from everything
  // The outline is yellow: B, G, R (0, 255, 255) = R, G, B (255, 255, 0) in the returned rgb image.
  const cv::Vec3b edge = out.at<cv::Vec3b>(40, 60);
  EXPECT_GT(edge[0], 200);
  EXPECT_GT(edge[1], 200);
  EXPECT_LT(edge[2], 100);
  EXPECT_EQ(out.at<cv::Vec3b>(40, 75), cv::Vec3b(100, 100, 100));  // inside the outline: not filled
}

TEST(RecognitionOverlay, RefusesMismatchedLayers) {
  const cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(0, 0, 0));
  InstanceSet other = one_leaf({0, 0, 5, 5}, 1);
  other.image_width = 64;
  OverlayLayer mismatched;
  mismatched.instances = &other;
  EXPECT_THROW(cornfusion::viz::recognition_overlay(img, {mismatched}, {}), std::invalid_argument);
  EXPECT_THROW(cornfusion::viz::recognition_overlay(img, {OverlayLayer()}, {}), std::invalid_argument);
  EXPECT_THROW(cornfusion::viz::recognition_overlay(cv::Mat(kH, kW, CV_8UC1), {}, {}), std::invalid_argument);
}

using cornfusion::runtime::Component;
using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ComponentOptions;
using cornfusion::runtime::Container;
using cornfusion::runtime::ContainerOptions;
using cornfusion::runtime::ParamValues;
using cornfusion::runtime::Qos;

class Source : public Component {
 public:
  explicit Source(const ComponentContext& ctx) : Component(ctx) {
    image_ = publisher<sensor_msgs::msg::Image>("/camera/color/image_raw", Qos::sensor_data());
    raw_ = publisher<corn_msgs::msg::InstanceArray>("/segmentation/instances", Qos::reliable());
    merged_ = publisher<corn_msgs::msg::InstanceArray>("/leaves/merged", Qos::reliable());
    features_ = publisher<corn_msgs::msg::CornFeatures>("/features", Qos::reliable());
    subscribe<sensor_msgs::msg::Image>("/overlay/image", Qos::sensor_data(), [this](std::shared_ptr<const sensor_msgs::msg::Image> m) {
      std::lock_guard<std::mutex> l(mutex_);
      out_.push_back(m);
    });
  }
  void frame(int64_t t_ns, bool with_merged, const std::string& encoding = "rgb8") {
    std_msgs::msg::Header h;
    h.stamp(cornfusion::common::from_nanoseconds(t_ns));
    h.frame_id("camera_color_optical_frame");
    corn_msgs::msg::CornFeatures f;
    f.header(h);
    corn_msgs::msg::CornFeature leaf;
    leaf.id(7);
    leaf.mean_distance_m(0.5);
    f.leaves().push_back(leaf);
    features_.publish(std::move(f));
    cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(100, 100, 100));
    auto msg = cornfusion::common::from_mat(img, "rgb8", h);
    msg.encoding(encoding);
    image_.publish(std::move(msg));
    raw_.publish(cornfusion::common::to_msg(one_leaf({20, 30, 30, 20}, 1), h));
    if (with_merged) merged_.publish(cornfusion::common::to_msg(one_leaf({60, 30, 30, 20}, 7), h));
  }
  std::size_t received() {
    std::lock_guard<std::mutex> l(mutex_);
    return out_.size();
  }
  std::mutex mutex_;
  std::vector<std::shared_ptr<const sensor_msgs::msg::Image>> out_;

 private:
  cornfusion::runtime::Publisher<sensor_msgs::msg::Image> image_;
  cornfusion::runtime::Publisher<corn_msgs::msg::InstanceArray> raw_, merged_;
  cornfusion::runtime::Publisher<corn_msgs::msg::CornFeatures> features_;
};

TEST(OverlayPublisher, DrawsPairedFramesAndCountsTheRest) {
  cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  ContainerOptions o;
  o.dds.enabled = false;
  o.diagnostics_period_s = 0.0;
  Container c(o);
  ComponentOptions so;
  so.name = "source";
  auto& src = static_cast<Source&>(c.add_factory([](const ComponentContext& ctx) { return std::make_unique<Source>(ctx); }, so));
  ComponentOptions oo;
  oo.name = "overlay";
  oo.parameters = ParamValues{{"features_topic", std::string("/features")}, {"max_pending_frames", int64_t{1}}};
  auto& overlay = c.add("cornfusion::viz::OverlayPublisher", oo);
  c.start();
  src.frame(1'000'000, true);
  src.frame(2'000'000, false);  // never complete: dropped when the next frame waits too
  src.frame(3'000'000, true);
  src.frame(4'000'000, true, "bgr8");  // not rgb8: counted, not drawn
  auto counter = [&](const char* k) {
    const auto m = overlay.counters();
    return m.count(k) != 0 ? m.at(k) : uint64_t{0};
  };
  ASSERT_TRUE(Container::wait_for([&] { return src.received() == 2 && counter("frames_incomplete") == 1 &&
                                               counter("malformed_unsupported_encoding") == 1; },
                                  std::chrono::seconds(10)));
  std::lock_guard<std::mutex> l(src.mutex_);
  EXPECT_EQ(cornfusion::common::to_nanoseconds(src.out_[0]->header().stamp()), 1'000'000);
  EXPECT_EQ(cornfusion::common::to_nanoseconds(src.out_[1]->header().stamp()), 3'000'000);
  EXPECT_EQ(src.out_[0]->encoding(), "rgb8");
  EXPECT_EQ(counter("features_missing"), 0u);
}

}  // namespace
