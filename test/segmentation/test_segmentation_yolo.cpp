// The yolov8_onnx backend through OpenCV DNN: the real Ultralytics YOLOv8n-seg export on bus.jpg
// (../shared/data/yolov8n-seg/, skipped when absent), the C++ decoding against the exported graph's own
// decoding layers, a tiny constructed ONNX with known outputs end to end, and the start-up errors.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cornfusion/segmentation/errors.hpp"
#include "cornfusion/segmentation/yolo_segmenter.hpp"
#include "tiny_onnx.hpp"

namespace {

namespace seg = cornfusion::segmentation;

const std::string kData = CORNFUSION_YOLO_DATA_DIR;  // ../shared/data/yolov8n-seg
const std::string kModel = kData + "/yolov8n-seg-coco-320.onnx";
const std::string kImage = kData + "/bus.jpg";

bool have_data() { return std::ifstream(kModel).good() && std::ifstream(kImage).good(); }

cv::Mat bus_rgb() {
  cv::Mat bgr = cv::imread(kImage, cv::IMREAD_COLOR);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

std::string temp_path(const std::string& name) { return std::string(CORNFUSION_BINARY_DIR) + "/test_segmentation_" + name; }

seg::SegmentationErrorCode start_error(const seg::YoloOptions& o) {
  try {
    seg::YoloSegmenter s(o);
  } catch (const seg::SegmentationError& e) {
    return e.code();
  }
  ADD_FAILURE() << "YoloSegmenter(" << o.model_path << ") did not throw";
  return seg::SegmentationErrorCode::kEmptyImage;
}

class SegmentationRealModel : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!have_data()) GTEST_SKIP() << "no " << kModel << " / bus.jpg (the shared test data): skipped";
  }
};

// Reference boxes for bus.jpg (image pixels, xyxy): the Ultralytics YOLOv8n result at 640 px as a third-party
// ONNX Runtime example publishes it (person 0.875 [670 376 809 878], person 0.869 [48 399 244 902], bus 0.863
// [21 229 798 754], person 0.82 [221 405 344 857], and the cut-off person 0.301 [0 551 67 873], which at 320 px
// falls below 0.25). It is the detection model at twice our input size, so not bit-comparable: at 320 px one
// input pixel is 3.4 image pixels, and 25 px (7 input pixels, 2.3 % of the image height) is the tolerance.
struct Expected {
  const char* name;
  float x1, y1, x2, y2;
};
constexpr Expected kReference[] = {{"bus", 21, 229, 798, 754},
                                   {"person", 48, 399, 244, 902},
                                   {"person", 670, 376, 809, 878},
                                   {"person", 221, 405, 344, 857}};
constexpr float kBoxTolerancePx = 25.0f;

TEST_F(SegmentationRealModel, ReadsNamesAndInputSizeFromTheModelAndFindsTheRawHead) {
  seg::YoloOptions o;
  o.model_path = kModel;
  seg::YoloSegmenter s(o);
  ASSERT_EQ(s.class_names().size(), 80u);
  EXPECT_EQ(s.class_names()[0], "person");
  EXPECT_EQ(s.class_names()[5], "bus");
  EXPECT_EQ(s.class_names()[79], "toothbrush");
  EXPECT_EQ(s.input_size(), 320);
  EXPECT_TRUE(s.raw_head());
  EXPECT_EQ(s.layout().levels, 3);
  EXPECT_EQ(s.layout().reg_max, 16);
  EXPECT_EQ(s.layout().num_coeffs, 32);
  EXPECT_EQ(s.layout().strides, (std::vector<int>{8, 16, 32}));
  EXPECT_EQ(s.layout().anchors, 2100);
}

TEST_F(SegmentationRealModel, FindsOneBusAndThreePersonsOnBusJpgNearTheReferenceBoxes) {
  seg::YoloOptions o;
  o.model_path = kModel;
  o.imgsz = 320;
  o.confidence_threshold = 0.25f;
  o.nms_iou_threshold = 0.45f;
  seg::YoloSegmenter s(o);
  const cv::Mat img = bus_rgb();
  ASSERT_EQ(img.size(), cv::Size(810, 1080));
  const seg::YoloOutput out = s.detect(img);
  std::map<std::string, int> count;
  for (const auto& d : out.detections) {
    ++count[s.class_names()[static_cast<std::size_t>(d.class_id)]];
    std::printf("  %-8s %.3f  box %6.1f %6.1f %6.1f %6.1f  mask %d px\n", s.class_names()[static_cast<std::size_t>(d.class_id)].c_str(),
                static_cast<double>(d.score), static_cast<double>(d.box.x), static_cast<double>(d.box.y),
                static_cast<double>(d.box.x + d.box.width), static_cast<double>(d.box.y + d.box.height),
                cv::countNonZero(d.mask));
  }
  EXPECT_EQ(out.detections.size(), 4u);
  EXPECT_EQ(count["bus"], 1);
  EXPECT_EQ(count["person"], 3);

  for (const auto& ref : kReference) {
    const seg::Detection* best = nullptr;
    float best_err = 1e9f;
    for (const auto& d : out.detections) {
      if (s.class_names()[static_cast<std::size_t>(d.class_id)] != ref.name) continue;
      const float err = std::max({std::abs(d.box.x - ref.x1), std::abs(d.box.y - ref.y1),
                                  std::abs(d.box.x + d.box.width - ref.x2), std::abs(d.box.y + d.box.height - ref.y2)});
      if (err < best_err) {
        best_err = err;
        best = &d;
      }
    }
    ASSERT_NE(best, nullptr) << ref.name;
    EXPECT_LE(best_err, kBoxTolerancePx) << ref.name << " at " << ref.x1 << "," << ref.y1;
    std::printf("  %-8s largest box edge difference to the reference %.1f px\n", ref.name, static_cast<double>(best_err));
    EXPECT_GT(best->score, 0.25f);
    // The mask: box-sized, inside its box by construction; it fills a plausible share of it (the bus, seen
    // obliquely, 65 % here: its box also holds the street under its body; a walking person 30-60 %, the one
    // cut off at the right edge, one leg in view, least), and its own bounding box nearly is the detection
    // box (IoU > 0.8).
    ASSERT_EQ(best->mask.size(), best->box_px.size());
    const double fill = cv::countNonZero(best->mask) / static_cast<double>(best->box_px.area());
    if (std::string(ref.name) == "bus") {
      EXPECT_GT(fill, 0.55) << ref.name;
      EXPECT_LT(fill, 0.90) << ref.name;
    } else {
      EXPECT_GT(fill, 0.25) << ref.name;
      EXPECT_LT(fill, 0.75) << ref.name;
    }
    const cv::Rect mb = cv::boundingRect(best->mask);
    const cv::Rect2f mbf(static_cast<float>(mb.x), static_cast<float>(mb.y), static_cast<float>(mb.width),
                         static_cast<float>(mb.height));
    const cv::Rect2f bf(0.0f, 0.0f, static_cast<float>(best->box_px.width), static_cast<float>(best->box_px.height));
    EXPECT_GT(seg::iou(mbf, bf), 0.8f) << ref.name;
  }
  EXPECT_GT(out.timings.forward_ms, 0.0);
}

TEST_F(SegmentationRealModel, RawDecodingEqualsTheExportedGraphsOwnDecodingLayers) {
  // The exporter's head computes (OpenCV 4.6 runs it up to, not including, the stride multiplication
  // /model.22/Mul_2): Concat_3 = decoded boxes (cx, cy, w, h) in grid cells, Sigmoid = the class scores.
  seg::YoloOptions o;
  o.model_path = kModel;
  seg::YoloSegmenter s(o);
  const cv::Mat img = bus_rgb();
  const auto ref = s.forward_layers(img, {"onnx_node!/model.22/Concat_3", "onnx_node!/model.22/Sigmoid"});
  ASSERT_EQ(ref.size(), 2u);
  ASSERT_EQ(ref[0].size[1], 4);
  ASSERT_EQ(ref[0].size[2], 2100);
  const auto all = seg::decode_raw_head(s.forward_raw(img), -1.0f);
  ASSERT_EQ(all.size(), 2100u);
  const float* box = ref[0].ptr<float>();
  const float* cls = ref[1].ptr<float>();
  double worst_box = 0.0, worst_score = 0.0;
  for (int a = 0; a < 2100; ++a) {
    const float stride = a < 1600 ? 8.0f : a < 2000 ? 16.0f : 32.0f;
    const auto& c = all[static_cast<std::size_t>(a)];
    ASSERT_EQ(c.anchor, a);
    const float cx = c.box.x + c.box.width / 2, cy = c.box.y + c.box.height / 2;
    worst_box = std::max({worst_box, static_cast<double>(std::abs(cx - box[a] * stride)),
                          static_cast<double>(std::abs(cy - box[2100 + a] * stride)),
                          static_cast<double>(std::abs(c.box.width - box[2 * 2100 + a] * stride)),
                          static_cast<double>(std::abs(c.box.height - box[3 * 2100 + a] * stride))});
    float best = 0.0f;
    for (int k = 0; k < 80; ++k) best = std::max(best, cls[k * 2100 + a]);
    worst_score = std::max(worst_score, static_cast<double>(std::abs(best - c.score)));
  }
  std::printf("  largest difference to the graph's decoding: box %.2e px, score %.2e\n", worst_box, worst_score);
  EXPECT_LT(worst_box, 2e-3);  // float rounding on coordinates up to 320 px
  EXPECT_LT(worst_score, 1e-6);
}

TEST_F(SegmentationRealModel, BadImagesThrowWithACode) {
  seg::YoloOptions o;
  o.model_path = kModel;
  seg::YoloSegmenter s(o);
  try {
    s.detect(cv::Mat());
    ADD_FAILURE() << "no throw";
  } catch (const seg::SegmentationError& e) {
    EXPECT_EQ(e.code(), seg::SegmentationErrorCode::kEmptyImage);
  }
  try {
    s.detect(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)));
    ADD_FAILURE() << "no throw";
  } catch (const seg::SegmentationError& e) {
    EXPECT_EQ(e.code(), seg::SegmentationErrorCode::kWrongImageType);
  }
  // A uniform grey image: no detections, no error.
  EXPECT_TRUE(s.detect(cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(114))).detections.empty());
}

TEST_F(SegmentationRealModel, DecodedHeadFailsOnOpenCv46WithAClearError) {
  seg::YoloOptions o;
  o.model_path = kModel;
  o.head = "decoded";
  try {
    seg::YoloSegmenter s(o);
    // A newer OpenCV may run the exporter's head: then it must agree with the raw one.
    seg::YoloOptions r = o;
    r.head = "raw";
    seg::YoloSegmenter raw(r);
    const auto a = s.detect(bus_rgb()), b = raw.detect(bus_rgb());
    EXPECT_EQ(a.detections.size(), b.detections.size());
  } catch (const seg::SegmentationError& e) {
    EXPECT_EQ(e.code(), seg::SegmentationErrorCode::kModelLayout);
    EXPECT_NE(std::string(e.what()).find("model_path"), std::string::npos) << e.what();
  }
}

// ---- a tiny constructed model ----------------------------------------------------------------------------

TEST(SegmentationTinyModel, KnownHeadOutputsGiveKnownInstancesEndToEnd) {
  const std::string path = temp_path("tiny_yolo.onnx");
  tiny_onnx::tiny_yolo().write(path);
  seg::YoloOptions o;
  o.model_path = path;
  seg::YoloSegmenter s(o);
  EXPECT_EQ(s.class_names(), (std::vector<std::string>{"leaf", "stalk"}));
  EXPECT_EQ(s.input_size(), 32);
  EXPECT_EQ(s.layout().strides, (std::vector<int>{16, 32}));
  // A 64 x 64 image: gain 0.5, no padding. Level 0's four cells are four leaves, one per quadrant
  // (score sigmoid(2)); level 1's cell a stalk covering everything (sigmoid(1)) whose mask is empty.
  const seg::YoloOutput out = s.detect(cv::Mat(64, 64, CV_8UC3, cv::Scalar(1, 2, 3)));
  ASSERT_EQ(out.detections.size(), 5u);
  const float leaf = 1.0f / (1.0f + std::exp(-2.0f)), stalk = 1.0f / (1.0f + std::exp(-1.0f));
  for (int i = 0; i < 4; ++i) {
    const auto& d = out.detections[static_cast<std::size_t>(i)];
    EXPECT_EQ(d.class_id, 0);
    EXPECT_NEAR(d.score, leaf, 1e-6f);
    EXPECT_EQ(d.anchor, i);  // equal scores: anchor order
    EXPECT_EQ(d.box_px, cv::Rect(32 * (i % 2), 32 * (i / 2), 32, 32));
    EXPECT_EQ(cv::countNonZero(d.mask), 32 * 32);
  }
  EXPECT_EQ(out.detections[4].class_id, 1);
  EXPECT_NEAR(out.detections[4].score, stalk, 1e-6f);
  EXPECT_EQ(out.detections[4].box_px, cv::Rect(0, 0, 64, 64));
  EXPECT_EQ(cv::countNonZero(out.detections[4].mask), 0);
  std::size_t empty = 0;
  const auto set = seg::to_instance_set(out.detections, {cornfusion::common::ObjectClass::kLeaf,
                                                         cornfusion::common::ObjectClass::kStalk},
                                        64, 64, true, &empty);
  EXPECT_EQ(set.instances.size(), 4u);
  EXPECT_EQ(empty, 1u);
  std::remove(path.c_str());
}

TEST(SegmentationTinyModel, ADecodedOutput0HeadRunsWhenOpenCvCanRunIt) {
  const std::string path = temp_path("tiny_decoded.onnx");
  tiny_onnx::tiny_decoded().write(path);
  for (const char* head : {"decoded", "auto"}) {  // auto: no raw head layers -> output0 / output1
    seg::YoloOptions o;
    o.model_path = path;
    o.head = head;
    seg::YoloSegmenter s(o);
    EXPECT_FALSE(s.raw_head()) << head;
    // A 64 x 32 image: gain 2 -> 0.5, resized 32 x 16, 8 px of padding on top. The anchor's box (12, 6)-(20, 10)
    // in the input is (24, -4)-(40, 4) in the image, clipped to (24, 0)-(40, 4); class 1 (0.9); a full mask.
    const seg::YoloOutput out = s.detect(cv::Mat(32, 64, CV_8UC3, cv::Scalar::all(50)));
    ASSERT_EQ(out.detections.size(), 1u) << head;
    const auto& d = out.detections[0];
    EXPECT_EQ(d.class_id, 1);
    EXPECT_NEAR(d.score, 0.9f, 1e-6f);
    EXPECT_NEAR(d.box.x, 24.0f, 1e-4f);
    EXPECT_NEAR(d.box.y, 0.0f, 1e-4f);
    EXPECT_NEAR(d.box.width, 16.0f, 1e-4f);
    EXPECT_NEAR(d.box.height, 4.0f, 1e-4f);
    EXPECT_EQ(d.box_px, cv::Rect(24, 0, 16, 4));
    EXPECT_EQ(cv::countNonZero(d.mask), 16 * 4);
    EXPECT_THROW(s.forward_raw(cv::Mat(32, 64, CV_8UC3, cv::Scalar::all(50))), seg::SegmentationError);
  }
  seg::YoloOptions raw;
  raw.model_path = path;
  raw.head = "raw";
  EXPECT_EQ(start_error(raw), seg::SegmentationErrorCode::kModelLayout);
  std::remove(path.c_str());
}

TEST(SegmentationTinyModel, ModelErrorsAtStartAreCodedAndNameModelPath) {
  using C = seg::SegmentationErrorCode;
  seg::YoloOptions o;
  EXPECT_EQ(start_error(o), C::kModelFile);  // empty path
  o.model_path = "no/such/model.onnx";
  EXPECT_EQ(start_error(o), C::kModelFile);
  {
    const std::string garbage = temp_path("garbage.onnx");
    std::ofstream(garbage) << "this is not a model";
    o.model_path = garbage;
    EXPECT_EQ(start_error(o), C::kModelFile);
    std::remove(garbage.c_str());
  }
  {
    const std::string path = temp_path("no_head.onnx");
    tiny_onnx::no_head().write(path);
    o.model_path = path;
    EXPECT_EQ(start_error(o), C::kModelLayout);  // auto: no raw head, and its one output is no output0 / output1
    o.head = "raw";
    EXPECT_EQ(start_error(o), C::kModelLayout);
    try {
      seg::YoloSegmenter s(o);
    } catch (const seg::SegmentationError& e) {
      EXPECT_NE(std::string(e.what()).find("model_path"), std::string::npos) << e.what();
    }
    std::remove(path.c_str());
  }
  {
    // Names that do not match the head's class count.
    tiny_onnx::Model m = tiny_onnx::tiny_yolo();
    m.metadata = {{"names", "{0: 'leaf'}"}};
    const std::string path = temp_path("three_names.onnx");
    m.write(path);
    o.model_path = path;
    o.head = "auto";
    EXPECT_EQ(start_error(o), C::kModelLayout);
    // No names at all: the fallback list is used; none either -> an error.
    m.metadata = {};
    m.write(path);
    EXPECT_EQ(start_error(o), C::kModelLayout);
    o.class_names = {"leaf", "stalk"};
    o.imgsz = 32;  // no metadata imgsz either
    seg::YoloSegmenter s(o);
    EXPECT_EQ(s.class_names()[1], "stalk");
    EXPECT_EQ(s.input_size(), 32);
    std::remove(path.c_str());
  }
}

}  // namespace
