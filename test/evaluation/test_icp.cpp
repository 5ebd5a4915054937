// The leaf ICP metric (cornfusion/evaluation/icp.hpp) on constructed truth images and predictions.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "cornfusion/evaluation/icp.hpp"

namespace {

using cornfusion::common::Contour;
using cornfusion::common::Instance;
using cornfusion::common::InstanceSet;
using cornfusion::common::ObjectClass;
using cornfusion::evaluation::IcpParams;
using cornfusion::evaluation::IcpTally;
using cornfusion::evaluation::recognise_leaves;

constexpr int kW = 160, kH = 120;

/// Truth images with rectangles of given ids and classes.
struct Truth {
  cv::Mat ids = cv::Mat::zeros(kH, kW, CV_32SC1);
  cv::Mat cls = cv::Mat::zeros(kH, kW, CV_8UC1);
  void add(cv::Rect r, int id, ObjectClass c) {
    ids(r).setTo(id);
    cls(r).setTo(static_cast<int>(c));
  }
};

/// The rectangle's outline as a contour whose filled polygon is exactly the rectangle's pixels.
Contour rect_contour(cv::Rect r) {
  const auto x0 = static_cast<float>(r.x), y0 = static_cast<float>(r.y);
  const auto x1 = static_cast<float>(r.x + r.width - 1), y1 = static_cast<float>(r.y + r.height - 1);
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

Instance leaf(uint32_t id, std::vector<cv::Rect> parts, ObjectClass c = ObjectClass::kLeaf) {
  Instance in;
  in.id = id;
  in.object_class = c;
  in.score = 0.9f;
  cv::Rect box = parts.front();
  for (const auto& r : parts) {
    in.contours.push_back(rect_contour(r));
    box |= r;
  }
  in.box = box;
  return in;
}

InstanceSet predictions(std::vector<Instance> in) {
  InstanceSet s;
  s.image_width = kW;
  s.image_height = kH;
  s.instances = std::move(in);
  return s;
}

IcpParams exact() {
  IcpParams p;
  p.boundary_tolerance_px = 0;
  return p;
}

TEST(Icp, AnExactInstanceIsComplete) {
  Truth t;
  t.add({10, 10, 40, 30}, 5, ObjectClass::kLeaf);
  const auto r = recognise_leaves(t.ids, t.cls, predictions({leaf(1, {{10, 10, 40, 30}})}), IcpParams{});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].truth_id, 5u);
  EXPECT_EQ(r[0].visible_px, 1200);
  EXPECT_DOUBLE_EQ(r[0].best_coverage, 1.0);
  EXPECT_DOUBLE_EQ(r[0].best_iou, 1.0);
  EXPECT_EQ(r[0].fragments, 1);
  EXPECT_TRUE(r[0].complete);
}

TEST(Icp, TwoHalvesAreFragmentsNotComplete) {
  Truth t;
  t.add({10, 10, 40, 30}, 5, ObjectClass::kLeaf);
  const auto r = recognise_leaves(t.ids, t.cls, predictions({leaf(1, {{10, 10, 20, 30}}), leaf(2, {{30, 10, 20, 30}})}),
                                  exact());
  ASSERT_EQ(r.size(), 1u);
  EXPECT_DOUBLE_EQ(r[0].best_coverage, 0.5);
  EXPECT_EQ(r[0].fragments, 2);
  EXPECT_FALSE(r[0].complete);
  // One instance holding both fragments (two contours, as a merge stage emits) is complete.
  const auto merged = recognise_leaves(t.ids, t.cls, predictions({leaf(3, {{10, 10, 20, 30}, {30, 10, 20, 30}})}),
                                       IcpParams{});
  EXPECT_TRUE(merged.at(0).complete);
}

TEST(Icp, CoverageThresholdIsInclusive) {
  Truth t;
  t.add({0, 0, 100, 10}, 7, ObjectClass::kLeaf);
  // 80 of 100 columns: coverage 0.80 exactly, IoU 0.80.
  EXPECT_TRUE(recognise_leaves(t.ids, t.cls, predictions({leaf(1, {{0, 0, 80, 10}})}), exact()).at(0).complete);
  EXPECT_FALSE(recognise_leaves(t.ids, t.cls, predictions({leaf(1, {{0, 0, 79, 10}})}), exact()).at(0).complete);
}

TEST(Icp, BoundaryToleranceForgivesAShavedEdgeNotAGap) {
  Truth t;
  t.add({0, 20, 100, 6}, 7, ObjectClass::kLeaf);  // a thin leaf, 6 px wide
  // Shaved by 2 px on both long sides: 1/3 of its pixels, coverage 0.33 exact, 1 within 2 px.
  const auto shaved = predictions({leaf(1, {{0, 22, 100, 2}})});
  EXPECT_FALSE(recognise_leaves(t.ids, t.cls, shaved, exact()).at(0).complete);
  IcpParams tolerant;
  tolerant.min_iou = 0.3;
  EXPECT_DOUBLE_EQ(recognise_leaves(t.ids, t.cls, shaved, tolerant).at(0).best_coverage, 1.0);
  EXPECT_TRUE(recognise_leaves(t.ids, t.cls, shaved, tolerant).at(0).complete);
  // Two halves 10 px apart: the gap is wider than twice the tolerance, still fragments.
  const auto halves = predictions({leaf(1, {{0, 20, 45, 6}}), leaf(2, {{55, 20, 45, 6}})});
  const auto r = recognise_leaves(t.ids, t.cls, halves, IcpParams{});
  EXPECT_LT(r.at(0).best_coverage, 0.8);
  EXPECT_EQ(r.at(0).fragments, 2);
  EXPECT_FALSE(r.at(0).complete);
}

TEST(Icp, ABlobOfThreeLeavesIsNotComplete) {
  Truth t;
  t.add({0, 0, 30, 30}, 1, ObjectClass::kLeaf);
  t.add({30, 0, 30, 30}, 2, ObjectClass::kLeaf);
  t.add({60, 0, 30, 30}, 3, ObjectClass::kLeaf);
  const auto r = recognise_leaves(t.ids, t.cls, predictions({leaf(9, {{0, 0, 90, 30}})}), exact());
  ASSERT_EQ(r.size(), 3u);
  for (const auto& x : r) {
    EXPECT_DOUBLE_EQ(x.best_coverage, 1.0);
    EXPECT_NEAR(x.best_iou, 1.0 / 3.0, 1e-12);
    EXPECT_FALSE(x.complete);
  }
}

TEST(Icp, SmallLeavesStalksAndStalkPredictionsAreNotCounted) {
  Truth t;
  t.add({0, 0, 10, 10}, 1, ObjectClass::kLeaf);    // 100 px < 300
  t.add({50, 0, 10, 80}, 2, ObjectClass::kStalk);  // a stalk
  t.add({100, 0, 30, 30}, 3, ObjectClass::kLeaf);
  // A stalk-class prediction over leaf 3 does not recognise it.
  const auto r = recognise_leaves(t.ids, t.cls, predictions({leaf(1, {{100, 0, 30, 30}}, ObjectClass::kStalk)}),
                                  IcpParams{});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].truth_id, 3u);
  EXPECT_EQ(r[0].best_instance, -1);
  EXPECT_FALSE(r[0].complete);
}

TEST(Icp, MasksAreUsedWhereTheInstanceHasOne) {
  Truth t;
  t.add({20, 20, 40, 40}, 4, ObjectClass::kLeaf);
  Instance in = leaf(1, {{0, 0, 100, 100}});  // contour far too large ...
  in.box = cv::Rect(20, 20, 40, 40);
  in.mask = cv::Mat(40, 40, CV_8UC1, cv::Scalar(255));  // ... but the mask is exact
  EXPECT_TRUE(recognise_leaves(t.ids, t.cls, predictions({in}), IcpParams{}).at(0).complete);
}

TEST(Icp, RefusesMismatchedInputs) {
  Truth t;
  InstanceSet p = predictions({});
  p.image_width = 80;
  EXPECT_THROW(recognise_leaves(t.ids, t.cls, p, IcpParams{}), std::invalid_argument);
  EXPECT_THROW(recognise_leaves(cv::Mat::zeros(kH, kW, CV_16UC1), t.cls, predictions({}), IcpParams{}),
               std::invalid_argument);
  IcpParams bad;
  bad.min_coverage = 0.0;
  EXPECT_THROW(recognise_leaves(t.ids, t.cls, predictions({}), bad), std::invalid_argument);
  bad = IcpParams{};
  bad.boundary_tolerance_px = -1;
  EXPECT_THROW(recognise_leaves(t.ids, t.cls, predictions({}), bad), std::invalid_argument);
  // No leaves in view: nothing counted.
  EXPECT_TRUE(recognise_leaves(t.ids, t.cls, predictions({}), IcpParams{}).empty());
}

TEST(Icp, TallyCountsPerGroup) {
  IcpTally tally;
  EXPECT_TRUE(std::isnan(tally.icp_pct()));
  cornfusion::evaluation::LeafRecognition yes, no;
  yes.complete = true;
  tally.add({yes, no}, 1);
  tally.add({yes, yes}, 2);
  EXPECT_EQ(tally.counted(), 4u);
  EXPECT_EQ(tally.complete(), 3u);
  EXPECT_DOUBLE_EQ(tally.icp_pct(), 75.0);
  EXPECT_DOUBLE_EQ(tally.icp_pct(1), 50.0);
  EXPECT_DOUBLE_EQ(tally.icp_pct(2), 100.0);
  EXPECT_TRUE(std::isnan(tally.icp_pct(3)));
}

}  // namespace
