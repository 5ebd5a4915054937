// The YOLOv8-seg decoding on hand-built tensors with known outputs: letterbox geometry, DFL boxes, anchors and
// strides, thresholds, per-class NMS, masks from prototypes, the InstanceSet conversion; the ONNX metadata
// reader and the class map.
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "cornfusion/segmentation/class_map.hpp"
#include "cornfusion/segmentation/errors.hpp"
#include "cornfusion/segmentation/onnx_metadata.hpp"
#include "cornfusion/segmentation/yolo_decode.hpp"
#include "cornfusion/segmentation/yolo_segmenter.hpp"
#include "tiny_onnx.hpp"

namespace {

namespace seg = cornfusion::segmentation;
using cornfusion::common::ObjectClass;

cv::Mat tensor(int c, int h, int w, float fill) { return cv::Mat(std::vector<int>{1, c, h, w}, CV_32F, cv::Scalar(fill)); }
float& at(cv::Mat& t, int c, int y, int x) { return t.ptr<float>()[(c * t.size[2] + y) * t.size[3] + x]; }

constexpr float kNever = -1e30f;  // a logit whose softmax weight / sigmoid is exactly 0

/// Sets side `side`'s bins at (y, x) to kNever except `bins`, which get logit 0 (equal weights).
void set_bins(cv::Mat& box, int reg_max, int side, int y, int x, std::vector<int> bins) {
  for (int i = 0; i < reg_max; ++i) at(box, side * reg_max + i, y, x) = kNever;
  for (int b : bins) at(box, side * reg_max + b, y, x) = 0.0f;
}

/// Two levels over a 32 px input: stride 16 (2 x 2 cells), stride 32 (1 x 1); reg_max 16, 2 classes, 2
/// coefficients, every class logit -10 (score 4.5e-5) unless set.
seg::HeadTensors two_level_head() {
  seg::HeadTensors t;
  t.input_size = 32;
  for (int g : {2, 1}) {
    cv::Mat box = tensor(64, g, g, 0.0f);
    t.box.push_back(box);
    t.cls.push_back(tensor(2, g, g, -10.0f));
    t.coeff.push_back(tensor(2, g, g, 0.0f));
  }
  t.protos = tensor(2, 8, 8, 0.0f);
  return t;
}

TEST(SegmentationLetterbox, MatchesUltralyticsRounding) {
  const auto bus = seg::Letterbox::of(810, 1080, 320);  // the test image: portrait
  EXPECT_DOUBLE_EQ(bus.gain, 320.0 / 1080.0);
  EXPECT_EQ(bus.resized_width, 240);
  EXPECT_EQ(bus.resized_height, 320);
  EXPECT_EQ(bus.pad_x, 40);
  EXPECT_EQ(bus.pad_y, 0);
  const auto cam = seg::Letterbox::of(640, 480, 320);
  EXPECT_EQ(cam.resized_width, 320);
  EXPECT_EQ(cam.resized_height, 240);
  EXPECT_EQ(cam.pad_y, 40);
  // An odd slack: 1 px of padding goes to the bottom (round(0.5 - 0.1) = 0 on top).
  const auto odd = seg::Letterbox::of(64, 63, 64);
  EXPECT_EQ(odd.resized_height, 63);
  EXPECT_EQ(odd.pad_y, 0);
  // Input box -> image box inverts the scale and the padding.
  const cv::Rect2f b = cam.to_image(cv::Rect2f(10.0f, 50.0f, 20.0f, 30.0f));
  EXPECT_FLOAT_EQ(b.x, 20.0f);
  EXPECT_FLOAT_EQ(b.y, 20.0f);
  EXPECT_FLOAT_EQ(b.width, 40.0f);
  EXPECT_FLOAT_EQ(b.height, 60.0f);
  EXPECT_THROW(seg::Letterbox::of(0, 10, 320), std::invalid_argument);
}

TEST(SegmentationLetterbox, PadsWith114AndKeepsTheImage) {
  const cv::Mat img(480, 640, CV_8UC3, cv::Scalar(10, 20, 30));
  const cv::Mat boxed = seg::letterbox_image(img, seg::Letterbox::of(640, 480, 320));
  ASSERT_EQ(boxed.size(), cv::Size(320, 320));
  EXPECT_EQ(boxed.at<cv::Vec3b>(0, 0), cv::Vec3b(114, 114, 114));
  EXPECT_EQ(boxed.at<cv::Vec3b>(39, 160), cv::Vec3b(114, 114, 114));
  EXPECT_EQ(boxed.at<cv::Vec3b>(40, 160), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(boxed.at<cv::Vec3b>(279, 160), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(boxed.at<cv::Vec3b>(280, 160), cv::Vec3b(114, 114, 114));
}

TEST(SegmentationDecode, DflAnchorsAndStridesGiveKnownBoxesExactly) {
  seg::HeadTensors t = two_level_head();
  // Level 0, cell (y 0, x 1): distances l = 1, t = 2.5, r = 4, b = 0.5 cells; class 1 with logit ln 3.
  set_bins(t.box[0], 16, 0, 0, 1, {1});
  set_bins(t.box[0], 16, 1, 0, 1, {2, 3});
  set_bins(t.box[0], 16, 2, 0, 1, {4});
  set_bins(t.box[0], 16, 3, 0, 1, {0, 1});
  at(t.cls[0], 1, 0, 1) = std::log(3.0f);
  at(t.coeff[0], 0, 0, 1) = 0.25f;
  at(t.coeff[0], 1, 0, 1) = -2.0f;
  // Level 1, its only cell: all sides 0.5 -> the whole 32 px input; class 0, logit 0 (score 0.5).
  for (int side = 0; side < 4; ++side) set_bins(t.box[1], 16, side, 0, 0, {0, 1});
  at(t.cls[1], 0, 0, 0) = 0.0f;

  const seg::HeadLayout h = seg::check_head(t);
  EXPECT_EQ(h.levels, 2);
  EXPECT_EQ(h.reg_max, 16);
  EXPECT_EQ(h.num_classes, 2);
  EXPECT_EQ(h.num_coeffs, 2);
  EXPECT_EQ(h.anchors, 5);
  EXPECT_EQ(h.strides, (std::vector<int>{16, 32}));

  const auto c = seg::decode_raw_head(t, 0.25f);
  ASSERT_EQ(c.size(), 2u);
  // anchor (1.5, 0.5) cells x 16: x1 = (1.5 - 1) 16, y1 = (0.5 - 2.5) 16, x2 = (1.5 + 4) 16, y2 = (0.5 + 0.5) 16.
  EXPECT_EQ(c[0].anchor, 1);
  EXPECT_EQ(c[0].class_id, 1);
  EXPECT_NEAR(c[0].score, 0.75f, 1e-6f);
  EXPECT_FLOAT_EQ(c[0].box.x, 8.0f);
  EXPECT_FLOAT_EQ(c[0].box.y, -32.0f);
  EXPECT_FLOAT_EQ(c[0].box.width, 80.0f);
  EXPECT_FLOAT_EQ(c[0].box.height, 48.0f);
  EXPECT_EQ(c[0].coeffs, (std::vector<float>{0.25f, -2.0f}));
  EXPECT_EQ(c[1].anchor, 4);  // level 1 follows level 0's four cells
  EXPECT_EQ(c[1].class_id, 0);
  EXPECT_FLOAT_EQ(c[1].score, 0.5f);
  EXPECT_FLOAT_EQ(c[1].box.x, 0.0f);
  EXPECT_FLOAT_EQ(c[1].box.y, 0.0f);
  EXPECT_FLOAT_EQ(c[1].box.width, 32.0f);
  EXPECT_FLOAT_EQ(c[1].box.height, 32.0f);
  // min_score < 0: every anchor; the threshold is exclusive (score 0.5 is not > 0.5).
  EXPECT_EQ(seg::decode_raw_head(t, -1.0f).size(), 5u);
  EXPECT_EQ(seg::decode_raw_head(t, 0.5f).size(), 1u);
}

TEST(SegmentationDecode, CheckHeadRejectsWrongShapes) {
  {
    auto t = two_level_head();
    t.box[0] = tensor(63, 2, 2, 0.0f);
    EXPECT_THROW(seg::check_head(t), std::invalid_argument);
  }
  {
    auto t = two_level_head();
    t.cls[1] = tensor(2, 2, 2, 0.0f);  // grid differs from the box tensor's
    EXPECT_THROW(seg::check_head(t), std::invalid_argument);
  }
  {
    auto t = two_level_head();
    t.input_size = 33;  // 2 x 2 cells do not divide 33 px
    EXPECT_THROW(seg::check_head(t), std::invalid_argument);
  }
  {
    auto t = two_level_head();
    t.protos = tensor(3, 8, 8, 0.0f);  // 3 prototypes, 2 coefficients
    EXPECT_THROW(seg::check_head(t), std::invalid_argument);
  }
  {
    auto t = two_level_head();
    t.coeff.pop_back();
    EXPECT_THROW(seg::check_head(t), std::invalid_argument);
  }
  EXPECT_THROW(seg::check_head(seg::HeadTensors{}), std::invalid_argument);
}

TEST(SegmentationDecode, DecodedOutput0GivesTheSameCandidates) {
  // [1, 4 + 2 + 1, 3]: anchor 1 is (cx 20, cy 10, w 8, h 4), class 1 score 0.9, coefficient 0.5.
  cv::Mat o(std::vector<int>{1, 7, 3}, CV_32F, cv::Scalar(0.0f));
  float* d = o.ptr<float>();
  const int n = 3;
  d[0 * n + 1] = 20.0f;
  d[1 * n + 1] = 10.0f;
  d[2 * n + 1] = 8.0f;
  d[3 * n + 1] = 4.0f;
  d[5 * n + 1] = 0.9f;
  d[6 * n + 1] = 0.5f;
  d[4 * n + 2] = 0.25f;  // exactly the threshold: not kept
  const auto c = seg::decode_output0(o, 1, 0.25f);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].anchor, 1);
  EXPECT_EQ(c[0].class_id, 1);
  EXPECT_FLOAT_EQ(c[0].score, 0.9f);
  EXPECT_FLOAT_EQ(c[0].box.x, 16.0f);
  EXPECT_FLOAT_EQ(c[0].box.y, 8.0f);
  EXPECT_FLOAT_EQ(c[0].box.width, 8.0f);
  EXPECT_FLOAT_EQ(c[0].box.height, 4.0f);
  EXPECT_EQ(c[0].coeffs, std::vector<float>{0.5f});
  EXPECT_THROW(seg::decode_output0(o, 3, 0.25f), std::invalid_argument);  // 7 rows < 4 + 1 + 3
  EXPECT_THROW(seg::decode_output0(tensor(7, 1, 3, 0.0f), 1, 0.25f), std::invalid_argument);
}

TEST(SegmentationDecode, IouOfKnownBoxes) {
  EXPECT_FLOAT_EQ(seg::iou({0, 0, 2, 1}, {0, 0, 2, 1}), 1.0f);
  EXPECT_FLOAT_EQ(seg::iou({0, 0, 2, 1}, {1, 0, 2, 1}), 1.0f / 3.0f);
  EXPECT_FLOAT_EQ(seg::iou({0, 0, 1, 1}, {2, 2, 1, 1}), 0.0f);
  EXPECT_FLOAT_EQ(seg::iou({0, 0, 0, 0}, {0, 0, 0, 0}), 0.0f);
}

seg::Candidate cand(int anchor, int cls, float score, cv::Rect2f box) {
  seg::Candidate c;
  c.anchor = anchor;
  c.class_id = cls;
  c.score = score;
  c.box = box;
  return c;
}

TEST(SegmentationDecode, NmsSuppressesOverlapsWithinAClassOnly) {
  std::vector<seg::Candidate> in = {
      cand(0, 0, 0.80f, {1, 0, 10, 10}),    // IoU 9/11 = 0.82 with anchor 1: suppressed
      cand(1, 0, 0.90f, {0, 0, 10, 10}),
      cand(2, 1, 0.70f, {1, 0, 10, 10}),    // the same box in another class: kept
      cand(3, 0, 0.60f, {6, 0, 10, 10}),    // IoU 4/16 = 0.25 with anchor 1: kept
      cand(4, 0, 0.60f, {30, 30, 5, 5}),    // a tie with anchor 3: after it (lower anchor first)
  };
  const auto kept = seg::nms_per_class(in, 0.45f, 100);
  std::vector<int> anchors;
  for (const auto& k : kept) anchors.push_back(k.anchor);
  EXPECT_EQ(anchors, (std::vector<int>{1, 2, 3, 4}));
  EXPECT_EQ(seg::nms_per_class(in, 0.45f, 2).size(), 2u);
  EXPECT_TRUE(seg::nms_per_class({}, 0.45f, 10).empty());
}

TEST(SegmentationDecode, MaskIsSigmoidOfCoefficientsTimesPrototypesCroppedToTheBox) {
  // 32 px input, 8 x 8 prototypes (4 px each); prototype 0 = +20 in columns 0..3, -20 in 4..7.
  cv::Mat protos = tensor(2, 8, 8, 0.0f);
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 8; ++x) at(protos, 0, y, x) = x < 4 ? 20.0f : -20.0f;
  }
  const auto lb = seg::Letterbox::of(32, 32, 32);
  seg::Candidate c = cand(0, 0, 0.9f, {4, 4, 24, 24});
  c.coeffs = {1.0f, 0.0f};
  const seg::Detection d = seg::to_detection(c, protos, lb, 32, 32, 0.5f);
  EXPECT_EQ(d.box_px, cv::Rect(4, 4, 24, 24));
  ASSERT_EQ(d.mask.size(), cv::Size(24, 24));
  ASSERT_EQ(d.mask.type(), CV_8UC1);
  // Bilinear between prototype columns 3 (1.0) and 4 (0.0): pixel 15 samples 0.625 (in), pixel 16 0.375 (out).
  for (int v = 0; v < 24; ++v) {
    for (int u = 0; u < 24; ++u) EXPECT_EQ(d.mask.at<uint8_t>(v, u), 4 + u < 16 ? 255 : 0) << u << "," << v;
  }
  // Coefficient -1 inverts it; a box whose edge splits a pixel clears the pixels whose centre is outside.
  c.coeffs = {-1.0f, 0.0f};
  c.box = {16.0f, 0.0f, 10.4f, 8.0f};  // x in [16, 26.4): pixel 26's centre 26.5 is outside
  const seg::Detection e = seg::to_detection(c, protos, lb, 32, 32, 0.5f);
  EXPECT_EQ(e.box_px, cv::Rect(16, 0, 11, 8));
  EXPECT_EQ(cv::countNonZero(e.mask), 10 * 8);
  EXPECT_EQ(cv::countNonZero(e.mask.col(10)), 0);
  // Without masks only the box.
  EXPECT_TRUE(seg::to_detection(c, protos, lb, 32, 32, 0.5f, false).mask.empty());
}

TEST(SegmentationDecode, DetectionsMapThroughTheLetterboxAndClipToTheImage) {
  const cv::Mat protos = tensor(1, 8, 8, 10.0f);  // full masks
  const auto lb = seg::Letterbox::of(64, 32, 32);  // gain 0.5, pad_y 8
  seg::Candidate c = cand(0, 0, 0.9f, {-4.0f, 8.0f, 20.0f, 16.0f});
  c.coeffs = {1.0f};
  const seg::Detection d = seg::to_detection(c, protos, lb, 64, 32, 0.5f);
  EXPECT_FLOAT_EQ(d.box.x, 0.0f);  // -8 clipped
  EXPECT_FLOAT_EQ(d.box.y, 0.0f);
  EXPECT_FLOAT_EQ(d.box.width, 32.0f);
  EXPECT_FLOAT_EQ(d.box.height, 32.0f);
  EXPECT_EQ(d.box_px, cv::Rect(0, 0, 32, 32));
  EXPECT_EQ(cv::countNonZero(d.mask), 32 * 32);
  // A box entirely outside still gives a 1 x 1 box inside the image.
  c.box = {40.0f, 8.0f, 5.0f, 5.0f};
  const seg::Detection e = seg::to_detection(c, protos, lb, 64, 32, 0.5f);
  EXPECT_EQ(e.box_px, cv::Rect(63, 0, 1, 10));
  EXPECT_EQ(cv::countNonZero(e.mask), 0);
}

TEST(SegmentationDecode, InstanceSetMapsClassesDropsUnmappedAndEmptyMasks) {
  std::vector<seg::Detection> dets(4);
  for (int i = 0; i < 4; ++i) {
    dets[static_cast<std::size_t>(i)].class_id = i % 3;
    dets[static_cast<std::size_t>(i)].score = 0.9f - 0.1f * static_cast<float>(i);
    dets[static_cast<std::size_t>(i)].box_px = cv::Rect(10 * i, 5, 8, 6);
    dets[static_cast<std::size_t>(i)].mask = cv::Mat(6, 8, CV_8UC1, cv::Scalar(255));
  }
  dets[3].mask.setTo(0);  // class 0 again, but an empty mask
  const std::vector<ObjectClass> map = {ObjectClass::kStalk, ObjectClass::kUnknown, ObjectClass::kLeaf};
  std::size_t empty = 0;
  const auto set = seg::to_instance_set(dets, map, 64, 48, true, &empty);
  EXPECT_EQ(set.image_width, 64);
  EXPECT_EQ(set.source, "yolov8_onnx");
  ASSERT_EQ(set.instances.size(), 2u);
  EXPECT_EQ(empty, 1u);
  EXPECT_EQ(set.instances[0].id, 1u);
  EXPECT_EQ(set.instances[0].object_class, ObjectClass::kStalk);
  EXPECT_EQ(set.instances[1].id, 2u);
  EXPECT_EQ(set.instances[1].object_class, ObjectClass::kLeaf);
  EXPECT_FLOAT_EQ(set.instances[1].score, 0.7f);
  EXPECT_EQ(set.instances[1].box, cv::Rect(20, 5, 8, 6));
  ASSERT_EQ(set.instances[1].contours.size(), 1u);
  // The contour runs through the boundary pixels' centres: the box's corners.
  EXPECT_EQ(cv::boundingRect(set.instances[1].contours[0]), cv::Rect(20, 5, 8, 6));
  EXPECT_EQ(set.instances[1].mask.size(), cv::Size(8, 6));
  EXPECT_TRUE(seg::to_instance_set(dets, map, 64, 48, false).instances[1].mask.empty());
}

// ---- ONNX metadata ------------------------------------------------------------------------------------

TEST(SegmentationOnnxMetadata, ReadsMetadataPropsAndSkipsTheRest) {
  tiny_onnx::Model m = tiny_onnx::no_head();
  m.metadata.emplace_back("imgsz", "[320, 320]");
  m.metadata.emplace_back("imgsz", "[64, 64]");  // a repeated key keeps the last
  const auto meta = seg::parse_onnx_metadata(m.bytes());
  ASSERT_EQ(meta.size(), 2u);
  EXPECT_EQ(meta.at("names"), "{0: 'leaf', 1: 'stalk'}");
  EXPECT_EQ(meta.at("imgsz"), "[64, 64]");
  EXPECT_TRUE(seg::parse_onnx_metadata("").empty());
  EXPECT_TRUE(seg::parse_onnx_metadata(tiny_onnx::Pb().i64(1, 8).bytes()).empty());
}

TEST(SegmentationOnnxMetadata, MalformedBytesThrow) {
  const std::string good = tiny_onnx::no_head().bytes();
  EXPECT_THROW(seg::parse_onnx_metadata(good.substr(0, good.size() - 3)), std::invalid_argument);  // truncated
  EXPECT_THROW(seg::parse_onnx_metadata(std::string("\x0f\x01", 2)), std::invalid_argument);      // wire type 7
  EXPECT_THROW(seg::parse_onnx_metadata(std::string(12, '\xff')), std::invalid_argument);         // endless varint
  EXPECT_THROW(seg::read_onnx_metadata("no/such/model.onnx"), std::invalid_argument);
}

TEST(SegmentationOnnxMetadata, DamagedFilesThrowOrParseButNeverCrash) {
  // Every truncation and 2000 seeded single-byte corruptions of a small model: parse_onnx_metadata either
  // returns or throws std::invalid_argument; nothing else (run under the sanitizers: no out-of-bounds read).
  const std::string good = tiny_onnx::tiny_yolo().bytes();
  std::size_t threw = 0;
  for (std::size_t n = 0; n < good.size(); n += 7) {
    try {
      seg::parse_onnx_metadata(good.substr(0, n));
    } catch (const std::invalid_argument&) {
      ++threw;
    }
  }
  EXPECT_GT(threw, 0u);
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::size_t> pos(0, good.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int k = 0; k < 2000; ++k) {
    std::string bad = good;
    bad[pos(rng)] = static_cast<char>(byte(rng));
    try {
      const auto meta = seg::parse_onnx_metadata(bad);
      if (meta.count("names")) {
        try {
          seg::parse_class_names(meta.at("names"));
        } catch (const std::invalid_argument&) {
        }
      }
    } catch (const std::invalid_argument&) {
    }
  }
}

TEST(SegmentationOnnxMetadata, ParsesUltralyticsNames) {
  EXPECT_EQ(seg::parse_class_names("{0: 'person', 1: \"o'clock\", 2: 'traffic light'}"),
            (std::vector<std::string>{"person", "o'clock", "traffic light"}));
  EXPECT_EQ(seg::parse_class_names("{1: 'stalk', 0: 'leaf',}"), (std::vector<std::string>{"leaf", "stalk"}));
  EXPECT_TRUE(seg::parse_class_names("").empty());
  EXPECT_TRUE(seg::parse_class_names("{}").empty());
  EXPECT_THROW(seg::parse_class_names("{1: 'a'}"), std::invalid_argument);           // indices not 0..n-1
  EXPECT_THROW(seg::parse_class_names("{0: 'a', 0: 'b'}"), std::invalid_argument);   // twice
  EXPECT_THROW(seg::parse_class_names("{0: 'a'"), std::invalid_argument);            // unterminated
  EXPECT_THROW(seg::parse_class_names("['a', 'b']"), std::invalid_argument);         // a list
  EXPECT_EQ(seg::parse_imgsz("[320, 320]"), 320);
  EXPECT_EQ(seg::parse_imgsz("640"), 640);
  EXPECT_EQ(seg::parse_imgsz("[320, 640]"), 0);
  EXPECT_EQ(seg::parse_imgsz(""), 0);
}

// ---- class map ------------------------------------------------------------------------------------------

TEST(SegmentationClassMap, ParsesAndResolvesAgainstTheModelsNames) {
  const auto m = seg::ClassMap::parse("classes: {person: stalk, bus: leaf}\nnames: [a, b]\n");
  EXPECT_EQ(m.names, (std::vector<std::string>{"a", "b"}));
  const auto r = m.resolve({"person", "bicycle", "car", "bus"});
  EXPECT_EQ(r, (std::vector<ObjectClass>{ObjectClass::kStalk, ObjectClass::kUnknown, ObjectClass::kUnknown,
                                         ObjectClass::kLeaf}));
}

seg::SegmentationErrorCode class_map_code(const std::string& yaml) {
  try {
    seg::ClassMap::parse(yaml);
  } catch (const seg::SegmentationError& e) {
    return e.code();
  }
  return seg::SegmentationErrorCode::kEmptyImage;  // "did not throw"
}

TEST(SegmentationClassMap, RejectsMalformedMaps) {
  using C = seg::SegmentationErrorCode;
  EXPECT_EQ(class_map_code("classes: {person: tree}"), C::kClassMap);  // not leaf / stalk
  EXPECT_EQ(class_map_code("classes: {}"), C::kClassMap);
  EXPECT_EQ(class_map_code("names: [a]"), C::kClassMap);                // no classes
  EXPECT_EQ(class_map_code("classes: {a: leaf}\nextra: 1"), C::kClassMap);
  EXPECT_EQ(class_map_code("classes: [a, b"), C::kClassMap);            // malformed YAML
  EXPECT_EQ(class_map_code("- 1\n- 2"), C::kClassMap);
  const auto m = seg::ClassMap::parse("classes: {leef: leaf}");
  EXPECT_THROW(m.resolve({"leaf", "stalk"}), seg::SegmentationError);  // a typo is an error, not silence
  EXPECT_THROW(seg::ClassMap::load("no/such/map.yaml"), seg::SegmentationError);
}

TEST(SegmentationClassMap, ShippedMapsParse) {
  for (const char* f : {"coco_test.yaml", "corn.yaml"}) {
    const auto m = seg::ClassMap::load(std::string(CORNFUSION_SOURCE_DIR) + "/config/segmentation/" + f);
    EXPECT_FALSE(m.classes.empty()) << f;
  }
}

}  // namespace
