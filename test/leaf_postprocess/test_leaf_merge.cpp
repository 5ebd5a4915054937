// Leaf merging (leaf_merge.hpp), parameterised over the two offset methods: fragments d px apart merge iff
// their expanded contours overlap (d < 2 r), union-find chains, closing vs inflated outline, metric radius,
// stalks untouched, labelled masks, and the bad inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>

#include "cornfusion/leaf_postprocess/error.hpp"
#include "cornfusion/leaf_postprocess/leaf_merge.hpp"
#include "fixtures.hpp"

namespace cornfusion::leaf_postprocess {
namespace {

using test::instance;
using test::rect;
using test::set_of;

/// The paper's merge rule (touching fragments merge too): what the merge-iff-overlap tests check.
LeafMergeParams params(OffsetMethod m, double r) {
  LeafMergeParams p;
  p.method = to_string(m);
  p.keep_touching_apart = false;
  p.radius_px = r;
  p.point_spacing_px = 0.5;
  p.arc_tolerance_px = 0.05;
  return p;
}

/// Two 30 x 20 leaves side by side, `gap` px apart (ids 7 and 3).
InstanceSet two_leaves(double gap) {
  return set_of({instance(7, {rect(100, 100, 30, 20)}), instance(3, {rect(130 + gap, 100, 30, 20)})});
}

template <typename E>
PostprocessErrorCode code_of(E&& fn) {
  try {
    fn();
  } catch (const PostprocessError& e) {
    return e.code();
  }
  ADD_FAILURE() << "no PostprocessError";
  return PostprocessErrorCode::kBadMask;
}

class LeafMerging : public ::testing::TestWithParam<OffsetMethod> {};

// Facing edges parallel at distance d: the expanded regions overlap iff d < 2 r. The circles method's
// outline lies within the arc tolerance of the exact one where circles are centred (both edges have
// points at their ends, aligned here), so the same threshold holds to 2 x the tolerance.
TEST_P(LeafMerging, TwoFragmentsMergeIffTheirExpandedContoursOverlap) {
  const double r = 5.0;
  const double margin = 2.0 * 0.05 + 0.01;
  for (const double d : {0.0, 3.0, 2.0 * r - margin, 2.0 * r + 0.01, 2.0 * r + 1.0, 25.0}) {
    const LeafMergeResult res = merge_leaves(two_leaves(d), params(GetParam(), r));
    const bool merged = res.instances.instances.size() == 1;
    EXPECT_EQ(merged, d < 2.0 * r) << "gap " << d;
    EXPECT_EQ(res.merged_leaves, merged ? 1u : 0u);
    EXPECT_EQ(res.leaf_fragments, 2u);
  }
}

TEST_P(LeafMerging, TouchingInstancesStayApartByDefault) {
  // keep_touching_apart (the default): a boundary the segmenter drew is kept; a gap is still bridged.
  LeafMergeParams p = params(GetParam(), 5.0);
  p.keep_touching_apart = true;
  LeafMergeResult res = merge_leaves(two_leaves(0.0), p);
  EXPECT_EQ(res.instances.instances.size(), 2u);
  EXPECT_EQ(res.links_refused_touching, 1u);
  res = merge_leaves(two_leaves(3.0), p);
  EXPECT_EQ(res.instances.instances.size(), 1u);
  EXPECT_EQ(res.links_refused_touching, 0u);
}

TEST_P(LeafMerging, MergedLeafKeepsItsFragmentIdsAndLabelsTheirPixels) {
  const LeafMergeResult res = merge_leaves(two_leaves(6.0), params(GetParam(), 5.0));
  ASSERT_EQ(res.instances.instances.size(), 1u);
  const common::Instance& leaf = res.instances.instances[0];
  EXPECT_EQ(leaf.id, 3u);
  EXPECT_EQ(leaf.fragment_ids, (std::vector<uint32_t>{3, 7}));
  EXPECT_EQ(leaf.object_class, common::ObjectClass::kLeaf);
  EXPECT_FLOAT_EQ(leaf.score, std::max(two_leaves(6.0).instances[0].score, two_leaves(6.0).instances[1].score));
  ASSERT_EQ(leaf.contours.size(), 1u);
  ASSERT_EQ(leaf.mask.size(), leaf.box.size());
  // Fragment 7 (label 2: fragment_ids[1]) on the left, fragment 3 (label 1) on the right, the gap 255.
  const auto at = [&](int x, int y) { return leaf.mask.at<uint8_t>(y - leaf.box.y, x - leaf.box.x); };
  EXPECT_EQ(at(110, 110), 2);
  EXPECT_EQ(at(150, 110), 1);
  EXPECT_EQ(at(133, 110), kGapLabel);
  // The outline survives the message round trip.
  EXPECT_NO_THROW(common::from_msg(common::to_msg(res.instances, std_msgs::msg::Header())));
}

// The closing fills the gap without inflating: two aligned rectangles 6 px apart close to one 66 x 20
// rectangle; the inflated outline (paper Fig. 4) is the union of the expansions, r larger all round.
TEST_P(LeafMerging, ClosingFillsTheGapWithoutInflatingAndInflatedDoesInflate) {
  const double r = 5.0;
  LeafMergeParams p = params(GetParam(), r);
  const double closed = area_px2(region_of(merge_leaves(two_leaves(6.0), p).instances.instances[0].contours));
  EXPECT_NEAR(closed, 66.0 * 20.0, 66.0 * 2 * 0.06 + 1.0);
  p.outline = "inflated";
  const double inflated = area_px2(region_of(merge_leaves(two_leaves(6.0), p).instances.instances[0].contours));
  const double expected = (66.0 + 2 * r) * (20.0 + 2 * r) - (4.0 - test::kPi) * r * r;
  EXPECT_NEAR(inflated, expected, 0.01 * expected);
  // Inflated also replaces a single leaf by its expansion; closing leaves it as it is.
  const InstanceSet one = set_of({instance(1, {rect(10, 10, 20, 20)})});
  EXPECT_GT(area_px2(region_of(merge_leaves(one, p).instances.instances[0].contours)), 400.0 + 4 * 20 * r * 0.9);
  p.outline = "closing";
  EXPECT_EQ(merge_leaves(one, p).instances.instances[0].contours, one.instances[0].contours);
}

// Union-find: A overlaps B, B overlaps C, A does not overlap C: one leaf of three fragments; D far away stays.
TEST_P(LeafMerging, OverlapsChainIntoOneLeaf) {
  const InstanceSet s = set_of({instance(1, {rect(0, 0, 20, 20)}), instance(2, {rect(26, 0, 20, 20)}),
                                instance(3, {rect(52, 0, 20, 20)}), instance(4, {rect(200, 200, 10, 10)})});
  const LeafMergeResult res = merge_leaves(s, params(GetParam(), 4.0));
  ASSERT_EQ(res.instances.instances.size(), 2u);
  EXPECT_EQ(res.instances.instances[0].fragment_ids, (std::vector<uint32_t>{1, 2, 3}));
  EXPECT_EQ(res.instances.instances[1].id, 4u);
  EXPECT_TRUE(res.instances.instances[1].fragment_ids.empty());
}

TEST_P(LeafMerging, StalksPassThroughUnchangedAndAreNotMerged) {
  const InstanceSet s = set_of({instance(1, {rect(0, 0, 20, 20)}), instance(2, {rect(22, 0, 4, 60)}, common::ObjectClass::kStalk),
                                instance(3, {rect(28, 0, 20, 20)})});
  LeafMergeParams p = params(GetParam(), 2.0);  // leaves 8 px apart: no merge; the stalk is 2 px from each
  const LeafMergeResult res = merge_leaves(s, p);
  ASSERT_EQ(res.instances.instances.size(), 3u);
  EXPECT_EQ(res.instances.instances[1].object_class, common::ObjectClass::kStalk);
  EXPECT_EQ(res.instances.instances[1].contours, s.instances[1].contours);
  EXPECT_EQ(res.merged_leaves, 0u);
  p.radius_px = 4.5;  // now the leaves merge across the stalk, which stays
  const LeafMergeResult res2 = merge_leaves(s, p);
  ASSERT_EQ(res2.instances.instances.size(), 2u);
  EXPECT_EQ(res2.instances.instances[0].fragment_ids, (std::vector<uint32_t>{1, 3}));
  EXPECT_EQ(res2.instances.instances[1].id, 2u);
}

// Metric radius r = fx d / z: 600 px x 10 mm / 0.5 m = 12 px bridges a 20 px gap; at 1.0 m (6 px) it does not.
TEST_P(LeafMerging, MetricRadiusFollowsDepth) {
  LeafMergeParams p = params(GetParam(), 1.0);
  p.radius_m = 0.01;
  const DepthFrame near = test::flat_depth(0.5);
  const LeafMergeResult a = merge_leaves(two_leaves(20.0), p, &near);
  EXPECT_EQ(a.instances.instances.size(), 1u);
  EXPECT_NEAR(a.radius_px[0], 12.0, 1e-9);
  const DepthFrame far = test::flat_depth(1.0);
  const LeafMergeResult b = merge_leaves(two_leaves(20.0), p, &far);
  EXPECT_EQ(b.instances.instances.size(), 2u);
  EXPECT_NEAR(b.radius_px[1], 6.0, 1e-9);
  // No valid depth: the pixel radius, counted.
  const DepthFrame none = test::flat_depth(0.0);
  const LeafMergeResult c = merge_leaves(two_leaves(20.0), p, &none);
  EXPECT_EQ(c.fragments_without_depth, 2u);
  EXPECT_EQ(c.radius_px[0], 1.0);
}

// The depth gate compares the two fragments' median depths near their contact: each one's pixels within
// r_i + r_j (10 px here) of the other's.
TEST_P(LeafMerging, DepthGateRefusesALinkAcrossADepthStepAtTheContact) {
  const LeafMergeParams p = params(GetParam(), 5.0);  // max_depth_step_m 0.05 (the default)
  DepthFrame d = test::flat_depth(0.5);
  test::paint_depth(d, rect(136, 100, 30, 20), 0.6);  // the right fragment (gap 6 px) 0.1 m behind
  const LeafMergeResult res = merge_leaves(two_leaves(6.0), p, &d);
  EXPECT_EQ(res.instances.instances.size(), 2u);
  EXPECT_EQ(res.links_refused_by_depth, 1u);
}

TEST_P(LeafMerging, DepthGateLooksOnlyNearTheContact) {
  const LeafMergeParams p = params(GetParam(), 5.0);
  DepthFrame d = test::flat_depth(0.5);
  // The right fragment (x 136-166) is far behind except within 10 px of the left one (x <= 140): the
  // fragments' own medians differ by 0.4 m, their depths at the contact agree.
  test::paint_depth(d, rect(143, 100, 30, 20), 0.9);
  LeafMergeResult res = merge_leaves(two_leaves(6.0), p, &d);
  EXPECT_EQ(res.instances.instances.size(), 1u);
  EXPECT_EQ(res.links_refused_by_depth, 0u);
  // The step moved into the contact zone: refused.
  test::paint_depth(d, rect(136, 100, 30, 20), 0.9);
  res = merge_leaves(two_leaves(6.0), p, &d);
  EXPECT_EQ(res.instances.instances.size(), 2u);
  EXPECT_EQ(res.links_refused_by_depth, 1u);
}

// The gap rule: the pixels the closing would fill between two fragments (here the 6 x 20 px strip between the
// facing edges, x 130-136) must not lie behind both fragments' contact depths by more than max_gap_depth_step_m
// in more than max_gap_behind_fraction of them. Both fragments at 0.5 m; what lies in the gap decides.
LeafMergeParams gap_rule(OffsetMethod m) {
  LeafMergeParams p = params(m, 5.0);
  p.max_gap_depth_step_m = 0.05;
  p.max_gap_behind_fraction = 0.5;
  return p;
}

TEST_P(LeafMerging, GapRuleLinksFragmentsWhoseGapLiesAtLeafDepth) {
  // One leaf, seen edge-on (or saturated) along the strip: the gap is the leaf itself, 0.5-0.53 m.
  DepthFrame d = test::flat_depth(0.5);
  test::paint_depth(d, rect(131, 100, 4, 20), 0.53);  // within the 0.05 m step
  const LeafMergeResult res = merge_leaves(two_leaves(6.0), gap_rule(GetParam()), &d);
  EXPECT_EQ(res.instances.instances.size(), 1u);
  EXPECT_EQ(res.links_refused_gap_behind, 0u);
  ASSERT_EQ(res.candidates.size(), 1u);
  const LinkCandidate& c = res.candidates[0];
  EXPECT_EQ(c.decision, LinkCandidate::Decision::kLinked);
  // The strip, 6 x 20 px with ±1 px of rasterisation at each facing edge and corner.
  EXPECT_NEAR(static_cast<double>(c.gap_px), 6.0 * 20.0, 2.0 * 20.0 + 8.0);
  EXPECT_EQ(c.gap_valid_px, c.gap_px);
  EXPECT_EQ(c.gap_behind_px, 0u);
  EXPECT_NEAR(c.contact_depth_i_m, 0.5, 1e-9);
  EXPECT_NEAR(c.contact_depth_j_m, 0.5, 1e-9);
}

TEST_P(LeafMerging, GapRuleLinksFragmentsWithAnOccluderInTheGap) {
  // A stalk in front of one leaf cuts it in two: the gap is nearer than the fragments.
  DepthFrame d = test::flat_depth(1.5);
  test::paint_depth(d, rect(100, 100, 30, 20), 0.5);
  test::paint_depth(d, rect(136, 100, 30, 20), 0.5);
  test::paint_depth(d, rect(130, 80, 6, 60), 0.3);
  const LeafMergeResult res = merge_leaves(two_leaves(6.0), gap_rule(GetParam()), &d);
  EXPECT_EQ(res.instances.instances.size(), 1u);
  EXPECT_EQ(res.links_refused_gap_behind, 0u);
}

TEST_P(LeafMerging, GapRuleRefusesALinkAcrossBackground) {
  // Two leaves side by side at the same depth, the ground 1 m behind them visible between: not one leaf.
  DepthFrame d = test::flat_depth(1.5);
  test::paint_depth(d, rect(100, 100, 30, 20), 0.5);
  test::paint_depth(d, rect(136, 100, 30, 20), 0.5);
  LeafMergeResult res = merge_leaves(two_leaves(6.0), gap_rule(GetParam()), &d);
  EXPECT_EQ(res.instances.instances.size(), 2u);
  EXPECT_EQ(res.links_refused_gap_behind, 1u);
  ASSERT_EQ(res.candidates.size(), 1u);
  EXPECT_EQ(res.candidates[0].decision, LinkCandidate::Decision::kGapBehind);
  EXPECT_NEAR(res.candidates[0].gap_median_depth_m, 1.5, 1e-9);
  // The paper's rule (and ours with the gap rule off) merges them; the depth gate alone does not see it.
  LeafMergeParams off = gap_rule(GetParam());
  off.max_gap_depth_step_m = 0.0;
  res = merge_leaves(two_leaves(6.0), off, &d);
  EXPECT_EQ(res.instances.instances.size(), 1u);
  EXPECT_EQ(res.links_refused_gap_behind, 0u);
  EXPECT_EQ(res.candidates[0].gap_px, 0u);  // not measured
}

TEST_P(LeafMerging, GapRuleCountsTheFractionBehind) {
  // The strip's upper 8 of 20 rows show the ground (40 %), the rest the leaf: refused iff the fraction allowed
  // is below that.
  DepthFrame d = test::flat_depth(1.5);
  test::paint_depth(d, rect(100, 100, 30, 20), 0.5);
  test::paint_depth(d, rect(136, 100, 30, 20), 0.5);
  test::paint_depth(d, rect(130, 108, 6, 13), 0.5);
  LeafMergeParams p = gap_rule(GetParam());
  LeafMergeResult res = merge_leaves(two_leaves(6.0), p, &d);
  ASSERT_EQ(res.candidates.size(), 1u);
  const double behind = static_cast<double>(res.candidates[0].gap_behind_px) /
                        static_cast<double>(res.candidates[0].gap_valid_px);
  EXPECT_NEAR(behind, 0.4, 0.1);
  EXPECT_EQ(res.instances.instances.size(), 1u);
  p.max_gap_behind_fraction = 0.25;
  res = merge_leaves(two_leaves(6.0), p, &d);
  EXPECT_EQ(res.instances.instances.size(), 2u);
  EXPECT_EQ(res.links_refused_gap_behind, 1u);
}

TEST_P(LeafMerging, GapRuleCountsGapPixelsWithoutDepthAsBehind) {
  // No valid depth in the gap (nothing within range there, or the sensor's holes): by default not the leaf,
  // refused; with gap_holes_behind = false only valid pixels count and there are none: no evidence, linked.
  DepthFrame d = test::flat_depth(0.5);
  test::paint_depth(d, rect(128, 95, 10, 30), 0.0);
  LeafMergeParams p = gap_rule(GetParam());
  LeafMergeResult res = merge_leaves(two_leaves(6.0), p, &d);
  EXPECT_EQ(res.instances.instances.size(), 2u);
  EXPECT_EQ(res.links_refused_gap_behind, 1u);
  ASSERT_EQ(res.candidates.size(), 1u);
  EXPECT_GT(res.candidates[0].gap_px, 60u);
  EXPECT_EQ(res.candidates[0].gap_valid_px, 0u);
  p.gap_holes_behind = false;
  res = merge_leaves(two_leaves(6.0), p, &d);
  EXPECT_EQ(res.instances.instances.size(), 1u);
  EXPECT_EQ(res.links_refused_gap_behind, 0u);
}

// require_contact_depth: a side with fewer than 5 valid depth pixels within r_i + r_j of the other gives no
// evidence that the two are one surface: not linked (the default), or linked as in the paper.
TEST_P(LeafMerging, NoDepthAtTheContactRefusesTheLinkUnlessAllowed) {
  DepthFrame d = test::flat_depth(0.5);
  test::paint_depth(d, rect(136, 100, 30, 20), 0.0);  // the right fragment without any return
  LeafMergeParams p = params(GetParam(), 5.0);
  p.max_gap_depth_step_m = 0.0;  // the contact rule alone
  ASSERT_TRUE(p.require_contact_depth);
  LeafMergeResult res = merge_leaves(two_leaves(6.0), p, &d);
  EXPECT_EQ(res.instances.instances.size(), 2u);
  EXPECT_EQ(res.links_refused_no_depth, 1u);
  ASSERT_EQ(res.candidates.size(), 1u);
  EXPECT_EQ(res.candidates[0].decision, LinkCandidate::Decision::kNoContactDepth);
  EXPECT_NEAR(res.candidates[0].contact_depth_i_m, 0.5, 1e-9);
  EXPECT_EQ(res.candidates[0].contact_depth_j_m, -1.0);
  p.require_contact_depth = false;
  res = merge_leaves(two_leaves(6.0), p, &d);
  EXPECT_EQ(res.instances.instances.size(), 1u);
  EXPECT_EQ(res.links_refused_no_depth, 0u);
  // Without a depth frame at all the depth rules cannot apply: the paper's rule.
  p.require_contact_depth = true;
  res = merge_leaves(two_leaves(6.0), p);
  EXPECT_EQ(res.instances.instances.size(), 1u);
}

INSTANTIATE_TEST_SUITE_P(Methods, LeafMerging, ::testing::Values(OffsetMethod::kCircles, OffsetMethod::kExactOffset),
                         [](const ::testing::TestParamInfo<OffsetMethod>& i) { return std::string(to_string(i.param)); });

TEST(LeafMergingInput, EmptyInstanceArrayGivesEmptyOutput) {
  const LeafMergeResult r = merge_leaves(set_of({}), LeafMergeParams{});
  EXPECT_TRUE(r.instances.instances.empty());
  EXPECT_EQ(r.instances.image_width, 640);
}

TEST(LeafMergingInput, BadInputsThrowCodedErrors) {
  LeafMergeParams p;
  EXPECT_EQ(code_of([] { merge_leaves(set_of({}, 0, 480), LeafMergeParams{}); }), PostprocessErrorCode::kBadBox);
  InstanceSet bad_mask = two_leaves(5.0);
  bad_mask.instances[0].mask = cv::Mat::zeros(3, 3, CV_8UC1);
  EXPECT_EQ(code_of([&] { merge_leaves(bad_mask, p); }), PostprocessErrorCode::kBadMask);
  InstanceSet outside = two_leaves(5.0);
  outside.instances[0].box.x = 630;
  EXPECT_EQ(code_of([&] { merge_leaves(outside, p); }), PostprocessErrorCode::kBadBox);
  p.radius_m = 0.01;
  EXPECT_THROW(merge_leaves(two_leaves(5.0), p), std::invalid_argument);  // metric without depth
  DepthFrame d = test::flat_depth(0.5);
  d.depth_mm.convertTo(d.depth_mm, CV_32FC1);
  EXPECT_EQ(code_of([&] { merge_leaves(two_leaves(5.0), p, &d); }), PostprocessErrorCode::kWrongDepthEncoding);
  d = test::flat_depth(0.5, 320, 240);
  EXPECT_EQ(code_of([&] { merge_leaves(two_leaves(5.0), p, &d); }), PostprocessErrorCode::kImageSizeMismatch);
  d = test::flat_depth(0.5);
  d.fx_px = 0.0;
  EXPECT_EQ(code_of([&] { merge_leaves(two_leaves(5.0), p, &d); }), PostprocessErrorCode::kBadFocal);
  LeafMergeParams wrong;
  wrong.method = "squares";
  EXPECT_THROW(merge_leaves(two_leaves(5.0), wrong), std::invalid_argument);
}

}  // namespace
}  // namespace cornfusion::leaf_postprocess
