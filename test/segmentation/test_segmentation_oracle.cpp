// The oracle backend on hand-made truth images: each error of the model on its own (probability 1 or 0),
// determinism per (seed, stamp), the truth ids, and bad inputs.
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "cornfusion/segmentation/errors.hpp"
#include "cornfusion/segmentation/oracle.hpp"

namespace {

namespace seg = cornfusion::segmentation;
using cornfusion::common::ObjectClass;

/// Truth images of 160 x 120: soil (id 7, class 0) everywhere; what a test draws on top.
struct Frame {
  cv::Mat ids = cv::Mat(120, 160, CV_32SC1, cv::Scalar(7));
  cv::Mat cls = cv::Mat(120, 160, CV_8UC1, cv::Scalar(0));
  cv::Mat rgb = cv::Mat(120, 160, CV_8UC3, cv::Scalar(90, 70, 50));
  void draw(const cv::Rect& r, int id, int object_class) {
    ids(r).setTo(id);
    cls(r).setTo(object_class);
    rgb(r).setTo(cv::Scalar(40, 140, 40));
  }
};

/// No errors at all: every truth instance comes out exactly.
seg::OracleParams perfect() {
  seg::OracleParams p;
  p.leaf_fragment_probability = 0.0;
  p.stalk_split_probability = 1.0;
  p.leaf_occlusion_split_probability = 1.0;
  p.boundary_jitter_px = 0.0;
  p.min_area_px = 0.0;
  p.small_area_px = 0.0;
  p.miss_probability = 0.0;
  p.class_confusion_probability = 0.0;
  return p;
}

TEST(SegmentationOracle, WithoutErrorsEveryTruthInstanceComesOutExactly) {
  Frame f;
  f.draw({10, 10, 30, 20}, 100, 1);   // a leaf
  f.draw({80, 5, 6, 100}, 200, 2);    // a stalk
  const auto r = seg::oracle_segment(f.ids, f.cls, f.rgb, perfect(), 1, 0);
  EXPECT_EQ(r.set.source, "oracle");
  EXPECT_EQ(r.set.image_width, 160);
  EXPECT_EQ(r.truth_instances, 2u);  // soil (id 7) is no instance
  ASSERT_EQ(r.set.instances.size(), 2u);
  EXPECT_EQ(r.truth_ids, (std::vector<uint32_t>{100, 200}));
  EXPECT_EQ(r.set.instances[0].object_class, ObjectClass::kLeaf);
  EXPECT_EQ(r.set.instances[0].box, cv::Rect(10, 10, 30, 20));
  EXPECT_EQ(r.set.instances[0].id, 100u * 256u);
  EXPECT_EQ(r.set.instances[0].id / 256u, r.truth_ids[0]);
  EXPECT_EQ(cv::countNonZero(r.set.instances[0].mask), 30 * 20);
  ASSERT_EQ(r.set.instances[0].contours.size(), 1u);
  EXPECT_EQ(cv::boundingRect(r.set.instances[0].contours[0]), cv::Rect(10, 10, 30, 20));
  EXPECT_EQ(r.set.instances[1].object_class, ObjectClass::kStalk);
  EXPECT_EQ(r.set.instances[1].box, cv::Rect(80, 5, 6, 100));
  EXPECT_GT(r.set.instances[0].score, 0.0f);
  EXPECT_LE(r.set.instances[0].score, 1.0f);
  // Without masks: contours only.
  auto p = perfect();
  p.masks = false;
  EXPECT_TRUE(seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0).set.instances[0].mask.empty());
}

TEST(SegmentationOracle, AnEdgeOnNeckBreaksALeafIntoFragments) {
  Frame f;
  // Two wide parts joined by a 2 px neck (seen edge-on), one truth leaf.
  f.draw({10, 40, 30, 30}, 100, 1);
  f.draw({40, 54, 30, 2}, 100, 1);
  f.draw({70, 40, 30, 30}, 100, 1);
  auto p = perfect();
  p.leaf_fragment_probability = 1.0;
  p.edge_on_width_px = 4.0;
  const auto r = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0);
  ASSERT_EQ(r.set.instances.size(), 2u);
  EXPECT_EQ(r.fragmented, 1u);
  EXPECT_EQ(r.truth_ids, (std::vector<uint32_t>{100, 100}));
  EXPECT_EQ(r.set.instances[0].id, 100u * 256u);
  EXPECT_EQ(r.set.instances[1].id, 100u * 256u + 1u);
  EXPECT_EQ(r.set.instances[0].box, cv::Rect(10, 40, 30, 30));
  EXPECT_EQ(r.set.instances[1].box, cv::Rect(70, 40, 30, 30));
  // Probability 0: the leaf stays whole.
  p.leaf_fragment_probability = 0.0;
  EXPECT_EQ(seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0).set.instances.size(), 1u);
}

TEST(SegmentationOracle, SaturatedLightBreaksALeaf) {
  Frame f;
  f.draw({10, 40, 100, 30}, 100, 1);
  f.rgb(cv::Rect(50, 40, 10, 30)).setTo(cv::Scalar(255, 254, 252));  // a blown-out band across the leaf
  auto p = perfect();
  p.leaf_fragment_probability = 1.0;
  p.edge_on_width_px = 0.0;
  p.saturation_level = 250;
  const auto r = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0);
  ASSERT_EQ(r.set.instances.size(), 2u);
  EXPECT_EQ(r.set.instances[0].box, cv::Rect(10, 40, 40, 30));
  EXPECT_EQ(r.set.instances[1].box, cv::Rect(60, 40, 50, 30));
  p.saturation_level = 256;  // off
  EXPECT_EQ(seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0).set.instances.size(), 1u);
}

TEST(SegmentationOracle, ALeafInFrontSplitsAStalk) {
  Frame f;
  f.draw({80, 5, 6, 110}, 200, 2);
  f.draw({60, 50, 50, 12}, 100, 1);  // the leaf covers the stalk's middle
  auto p = perfect();
  p.stalk_split_probability = 1.0;
  auto r = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0);
  std::vector<cv::Rect> stalks;
  for (const auto& in : r.set.instances) {
    if (in.object_class == ObjectClass::kStalk) stalks.push_back(in.box);
  }
  ASSERT_EQ(stalks.size(), 2u);
  EXPECT_EQ(stalks[0], cv::Rect(80, 5, 6, 45));
  EXPECT_EQ(stalks[1], cv::Rect(80, 62, 6, 53));
  // Never split: one stalk instance with one contour per piece.
  p.stalk_split_probability = 0.0;
  r = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0);
  ASSERT_EQ(r.set.instances.size(), 2u);
  const auto& stalk = r.set.instances[1].object_class == ObjectClass::kStalk ? r.set.instances[1] : r.set.instances[0];
  EXPECT_EQ(stalk.box, cv::Rect(80, 5, 6, 110));
  EXPECT_EQ(stalk.contours.size(), 2u);
  EXPECT_EQ(cv::countNonZero(stalk.mask), 6 * 45 + 6 * 53);
}

TEST(SegmentationOracle, AStalkInFrontSplitsALeafOnlyWithTheOcclusionProbability) {
  Frame f;
  f.draw({20, 40, 100, 20}, 100, 1);  // a leaf
  f.draw({65, 5, 8, 110}, 200, 2);    // a stalk in front of its middle
  auto p = perfect();
  auto leaves = [&](const seg::OracleResult& r) {
    std::vector<const cornfusion::common::Instance*> l;
    for (const auto& in : r.set.instances) {
      if (in.object_class == ObjectClass::kLeaf) l.push_back(&in);
    }
    return l;
  };
  p.leaf_occlusion_split_probability = 1.0;
  EXPECT_EQ(leaves(seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0)).size(), 2u);
  p.leaf_occlusion_split_probability = 0.0;  // one instance, both visible parts as its contours
  const auto r = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0);
  const auto l = leaves(r);
  ASSERT_EQ(l.size(), 1u);
  EXPECT_EQ(l[0]->contours.size(), 2u);
  EXPECT_EQ(l[0]->box, cv::Rect(20, 40, 100, 20));
  EXPECT_EQ(r.fragmented, 0u);
}

TEST(SegmentationOracle, SmallPiecesAndRandomMissesAreDropped) {
  Frame f;
  f.draw({10, 10, 4, 4}, 100, 1);     // 16 px: below min_area_px
  f.draw({30, 10, 10, 10}, 101, 1);   // 100 px: small
  f.draw({60, 10, 30, 30}, 102, 2);   // 900 px
  auto p = perfect();
  p.min_area_px = 20.0;
  p.small_area_px = 150.0;
  p.small_miss_probability = 1.0;
  auto r = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0);
  ASSERT_EQ(r.set.instances.size(), 1u);
  EXPECT_EQ(r.truth_ids[0], 102u);
  EXPECT_EQ(r.missed, 2u);
  p.small_miss_probability = 0.0;
  EXPECT_EQ(seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0).set.instances.size(), 2u);
  p.miss_probability = 1.0;
  EXPECT_TRUE(seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0).set.instances.empty());
}

// Misses are per instance (a detection is found or not as a whole): a small visible part of an occluded leaf
// found as one instance with the rest stays, while the same part found on its own is a small instance.
TEST(SegmentationOracle, ASmallPartOfALeafFoundAsOneInstanceIsNotMissedOnItsOwn) {
  Frame f;
  f.draw({20, 40, 100, 20}, 100, 1);  // a leaf: 2000 px
  f.draw({105, 5, 8, 110}, 200, 2);   // a stalk in front, leaving the leaf's tip (7 x 20 = 140 px) beside it
  auto p = perfect();
  p.small_area_px = 150.0;
  p.small_miss_probability = 1.0;
  p.leaf_occlusion_split_probability = 0.0;  // one instance: 1700 + 140 px, not small
  auto r = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0);
  ASSERT_EQ(r.truth_ids.front(), 100u);
  EXPECT_EQ(r.missed, 0u);
  EXPECT_EQ(r.set.instances.front().contours.size(), 2u);
  EXPECT_EQ(cv::countNonZero(r.set.instances.front().mask), 85 * 20 + 7 * 20);
  p.leaf_occlusion_split_probability = 1.0;  // one instance per part: the 140 px tip is a small instance
  r = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0);
  ASSERT_EQ(r.truth_ids.front(), 100u);
  EXPECT_EQ(r.missed, 1u);
  EXPECT_EQ(r.set.instances.front().box, cv::Rect(20, 40, 85, 20));
  EXPECT_EQ(r.truth_ids.size(), 2u);  // the leaf's large part and the stalk
  // A missed instance loses all its pieces: with miss_probability 1 nothing is found, each piece counted.
  p.leaf_occlusion_split_probability = 0.0;
  p.miss_probability = 1.0;
  r = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0);
  EXPECT_TRUE(r.set.instances.empty());
  EXPECT_EQ(r.missed, 3u);  // the leaf's two parts and the stalk
}

TEST(SegmentationOracle, ClassConfusionSwapsLeafAndStalk) {
  Frame f;
  f.draw({10, 10, 30, 20}, 100, 1);
  f.draw({80, 5, 6, 100}, 200, 2);
  auto p = perfect();
  p.class_confusion_probability = 1.0;
  const auto r = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 1, 0);
  ASSERT_EQ(r.set.instances.size(), 2u);
  EXPECT_EQ(r.set.instances[0].object_class, ObjectClass::kStalk);
  EXPECT_EQ(r.set.instances[1].object_class, ObjectClass::kLeaf);
}

TEST(SegmentationOracle, BoundaryJitterMovesTheBoundaryBySigma) {
  Frame f;
  f.draw({40, 30, 80, 60}, 100, 1);
  auto p = perfect();
  p.boundary_jitter_px = 2.0;
  p.jitter_scale_px = 8.0;
  const auto r = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 3, 0);
  ASSERT_EQ(r.set.instances.size(), 1u);
  const auto& in = r.set.instances[0];
  // Full-image masks of truth and output: they differ along the boundary only, by about sigma on average.
  cv::Mat out = cv::Mat::zeros(120, 160, CV_8UC1);
  in.mask.copyTo(out(in.box));
  cv::Mat truth = cv::Mat::zeros(120, 160, CV_8UC1);
  truth(cv::Rect(40, 30, 80, 60)).setTo(255);
  cv::Mat diff;
  cv::bitwise_xor(out, truth, diff);
  const double perimeter = 2.0 * (80 + 60);
  const double mean_shift = cv::countNonZero(diff) / perimeter;  // |displacement| averaged along the boundary
  // E|N(0, sigma)| = 0.8 sigma = 1.6 px; the field's normalisation and pixel rounding widen it.
  EXPECT_GT(mean_shift, 0.5);
  EXPECT_LT(mean_shift, 3.5);
  // Nothing moves farther than a generous 5 sigma from the truth boundary.
  EXPECT_TRUE(in.box.x >= 40 - 10 && in.box.x + in.box.width <= 120 + 10);
}

TEST(SegmentationOracle, SameSeedAndStampAreReproducibleOthersDiffer) {
  Frame f;
  for (int k = 0; k < 6; ++k) f.draw({5 + 25 * k, 20, 20, 60}, 100 + k, 1 + k % 2);
  const seg::OracleParams p;  // the defaults: every error on
  const auto mask_sum = [](const seg::OracleResult& r) {
    double s = 0.0;
    for (const auto& in : r.set.instances) s += cv::countNonZero(in.mask) + 1000.0 * in.box.x + static_cast<double>(in.score);
    return s;
  };
  const auto a = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 5, 1'000'000);
  const auto b = seg::oracle_segment(f.ids, f.cls, f.rgb, p, 5, 1'000'000);
  ASSERT_EQ(a.set.instances.size(), b.set.instances.size());
  for (std::size_t i = 0; i < a.set.instances.size(); ++i) {
    EXPECT_EQ(a.set.instances[i].box, b.set.instances[i].box);
    EXPECT_EQ(cv::countNonZero(a.set.instances[i].mask != b.set.instances[i].mask), 0);
    EXPECT_EQ(a.set.instances[i].score, b.set.instances[i].score);
  }
  EXPECT_NE(mask_sum(a), mask_sum(seg::oracle_segment(f.ids, f.cls, f.rgb, p, 6, 1'000'000)));
  EXPECT_NE(mask_sum(a), mask_sum(seg::oracle_segment(f.ids, f.cls, f.rgb, p, 5, 2'000'000)));
  // Instance ids are unique within the frame.
  std::set<uint32_t> ids;
  for (const auto& in : a.set.instances) EXPECT_TRUE(ids.insert(in.id).second);
}

TEST(SegmentationOracle, AnImageWithoutPlantsGivesNoInstances) {
  Frame f;
  const auto r = seg::oracle_segment(f.ids, f.cls, f.rgb, seg::OracleParams{}, 1, 0);
  EXPECT_TRUE(r.set.instances.empty());
  EXPECT_EQ(r.truth_instances, 0u);
}

seg::SegmentationErrorCode oracle_error(const cv::Mat& ids, const cv::Mat& cls, const cv::Mat& rgb) {
  try {
    seg::oracle_segment(ids, cls, rgb, seg::OracleParams{}, 1, 0);
  } catch (const seg::SegmentationError& e) {
    return e.code();
  }
  ADD_FAILURE() << "oracle_segment did not throw";
  return seg::SegmentationErrorCode::kModelFile;
}

TEST(SegmentationOracle, BadInputsThrowWithACode) {
  using C = seg::SegmentationErrorCode;
  Frame f;
  EXPECT_EQ(oracle_error(cv::Mat(), f.cls, f.rgb), C::kEmptyImage);
  EXPECT_EQ(oracle_error(f.ids, f.cls, cv::Mat()), C::kEmptyImage);
  cv::Mat ids16;
  f.ids.convertTo(ids16, CV_16UC1);
  EXPECT_EQ(oracle_error(ids16, f.cls, f.rgb), C::kWrongImageType);
  EXPECT_EQ(oracle_error(f.ids, f.ids, f.rgb), C::kWrongImageType);
  EXPECT_EQ(oracle_error(f.ids, f.cls, f.cls), C::kWrongImageType);
  EXPECT_EQ(oracle_error(f.ids(cv::Rect(0, 0, 80, 60)).clone(), f.cls, f.rgb), C::kSizeMismatch);
  EXPECT_EQ(oracle_error(f.ids, f.cls, f.rgb(cv::Rect(0, 0, 159, 120)).clone()), C::kSizeMismatch);
}

TEST(SegmentationOracle, InstanceIdsEncodeTheTruthId) {
  EXPECT_EQ(seg::oracle_instance_id(5, 0), 1280u);
  EXPECT_EQ(seg::oracle_instance_id(5, 3) / 256u, 5u);
  EXPECT_EQ(seg::oracle_instance_id((1u << 24) - 1, 255), 0xFFFFFFFFu);
  EXPECT_GE(seg::oracle_instance_id(1u << 24, 0), 0xFFFF0000u);  // too large to encode: from the top
}

}  // namespace
