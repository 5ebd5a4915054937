// The overlap check (overlap_check.hpp) on merged leaves over synthetic depth: two leaves at different
// depths merged in the image are split again (or the primary kept), one curved leaf stays whole, a few
// flying pixels do not split; and the Euclidean clustering against a brute-force reference.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "cornfusion/leaf_postprocess/error.hpp"
#include "cornfusion/leaf_postprocess/euclidean_cluster.hpp"
#include "cornfusion/leaf_postprocess/leaf_merge.hpp"
#include "cornfusion/leaf_postprocess/overlap_check.hpp"
#include "fixtures.hpp"

namespace cornfusion::leaf_postprocess {
namespace {

using test::instance;
using test::rect;
using test::set_of;

class LeafOverlap : public ::testing::TestWithParam<OffsetMethod> {
 protected:
  /// Merges `s` with a 10 px radius of the method under test; expects one merged leaf.
  InstanceSet merged(const InstanceSet& s) {
    LeafMergeParams p;
    p.method = to_string(GetParam());
    p.radius_px = 10.0;
    InstanceSet out = merge_leaves(s, p).instances;
    EXPECT_EQ(out.instances.size(), 1u);
    return out;
  }
};

// Leaf A (ids 1, 2: 80 x 40 px in two fragments) at 0.60 m, leaf B (id 5: 40 x 40 px) at 0.90 m behind it,
// touching A in the image: merged into one, then split: A (primary: more points) and B.
TEST_P(LeafOverlap, SplitsTwoLeavesAtDifferentDepths) {
  DepthFrame d = test::flat_depth(2.0);
  const Contour a1 = rect(100, 100, 38, 40), a2 = rect(146, 100, 42, 40), b = rect(196, 100, 40, 40);
  test::paint_depth(d, rect(100, 100, 88, 40), 0.60);  // A, its gap included (the curled part YOLO missed)
  test::paint_depth(d, b, 0.90);
  const InstanceSet m = merged(set_of({instance(1, {a1}), instance(2, {a2}), instance(5, {b})}));
  ASSERT_EQ(m.instances[0].fragment_ids, (std::vector<uint32_t>{1, 2, 5}));
  const OverlapCheckResult r = check_overlap(m, d, OverlapCheckParams{});
  EXPECT_EQ(r.checked, 1u);
  EXPECT_EQ(r.split, 1u);
  ASSERT_EQ(r.instances.instances.size(), 2u);
  const common::Instance& primary = r.instances.instances[0];
  EXPECT_EQ(primary.fragment_ids, (std::vector<uint32_t>{1, 2}));
  EXPECT_EQ(primary.id, 1u);
  ASSERT_EQ(primary.contours.size(), 1u);  // the gap on A's surface joins A's fragments
  EXPECT_NEAR(area_px2(region_of(primary.contours)), 88.0 * 40.0, 0.05 * 88.0 * 40.0);
  const common::Instance& other = r.instances.instances[1];
  EXPECT_EQ(other.fragment_ids, (std::vector<uint32_t>{5}));
  EXPECT_EQ(other.id, 5u);
  EXPECT_NEAR(area_px2(region_of(other.contours)), 40.0 * 40.0, 0.1 * 40.0 * 40.0);
  EXPECT_NO_THROW(common::from_msg(common::to_msg(r.instances, std_msgs::msg::Header())));

  OverlapCheckParams keep;
  keep.on_overlap = "keep_primary";  // the paper's rule: the others are removed
  const OverlapCheckResult k = check_overlap(m, d, keep);
  ASSERT_EQ(k.instances.instances.size(), 1u);
  EXPECT_EQ(k.instances.instances[0].fragment_ids, (std::vector<uint32_t>{1, 2}));
  EXPECT_EQ(k.dropped_leaves, 1u);
}

// One leaf curled about a vertical axis (depth 0.5 .. 0.8 m along a half cylinder), seen in two fragments
// with the curl between them: one surface, kept whole.
TEST_P(LeafOverlap, KeepsOneCurvedLeafWhole) {
  DepthFrame d = test::flat_depth(2.0);
  for (int v = 100; v < 160; ++v) {
    for (int u = 100; u < 260; ++u) {
      const double t = (u - 100) / 160.0 * test::kPi;
      d.depth_mm.at<uint16_t>(v, u) = static_cast<uint16_t>(std::lround(1000.0 * (0.5 + 0.3 * std::sin(t))));
    }
  }
  const InstanceSet m = merged(set_of({instance(4, {rect(100, 100, 70, 60)}), instance(9, {rect(186, 100, 74, 60)})}));
  const OverlapCheckResult r = check_overlap(m, d, OverlapCheckParams{});
  EXPECT_EQ(r.checked, 1u);
  EXPECT_EQ(r.split, 0u);
  ASSERT_EQ(r.instances.instances.size(), 1u);
  EXPECT_EQ(r.instances.instances[0].fragment_ids, (std::vector<uint32_t>{4, 9}));
  EXPECT_EQ(r.instances.instances[0].contours, m.instances[0].contours);
}

// A handful of flying pixels behind the leaf make a cluster too small to be a surface.
TEST_P(LeafOverlap, FlyingPixelsDoNotSplit) {
  DepthFrame d = test::flat_depth(0.7);
  for (int k = 0; k < 6; ++k) d.depth_mm.at<uint16_t>(110 + 2 * k, 120) = 1500;
  const InstanceSet m = merged(set_of({instance(1, {rect(100, 100, 40, 40)}), instance(2, {rect(150, 100, 40, 40)})}));
  const OverlapCheckResult r = check_overlap(m, d, OverlapCheckParams{});
  EXPECT_EQ(r.split, 0u);
  EXPECT_EQ(r.instances.instances.size(), 1u);
}

INSTANTIATE_TEST_SUITE_P(Methods, LeafOverlap, ::testing::Values(OffsetMethod::kCircles, OffsetMethod::kExactOffset),
                         [](const ::testing::TestParamInfo<OffsetMethod>& i) { return std::string(to_string(i.param)); });

TEST(LeafOverlapInput, UnmergedInstancesAndEmptyInputPassThrough) {
  const DepthFrame d = test::flat_depth(0.5);
  EXPECT_TRUE(check_overlap(set_of({}), d, {}).instances.instances.empty());
  const InstanceSet s = set_of({instance(1, {rect(0, 0, 10, 10)}), instance(2, {rect(40, 0, 5, 30)}, common::ObjectClass::kStalk)});
  const OverlapCheckResult r = check_overlap(s, d, {});
  EXPECT_EQ(r.checked, 0u);
  ASSERT_EQ(r.instances.instances.size(), 2u);
  EXPECT_EQ(r.instances.instances[1].object_class, common::ObjectClass::kStalk);
}

TEST(LeafOverlapInput, BadDepthThrowsCodedErrors) {
  const InstanceSet s = set_of({instance(1, {rect(0, 0, 10, 10)})});
  const auto code = [&](const DepthFrame& d) {
    try {
      check_overlap(s, d, {});
    } catch (const PostprocessError& e) {
      return e.code();
    }
    ADD_FAILURE() << "no PostprocessError";
    return PostprocessErrorCode::kBadMask;
  };
  DepthFrame d = test::flat_depth(0.5);
  d.depth_mm.convertTo(d.depth_mm, CV_32FC1);
  EXPECT_EQ(code(d), PostprocessErrorCode::kWrongDepthEncoding);
  EXPECT_EQ(code(DepthFrame{}), PostprocessErrorCode::kWrongDepthEncoding);
  EXPECT_EQ(code(test::flat_depth(0.5, 640, 479)), PostprocessErrorCode::kImageSizeMismatch);
  d = test::flat_depth(0.5);
  d.fy_px = std::nan("");
  EXPECT_EQ(code(d), PostprocessErrorCode::kBadFocal);
}

// Seeded blobs and uniform noise: the clusters are exactly the connected components of the "within
// tolerance" graph (brute force, O(n^2)).
TEST(LeafEuclideanClusters, MatchBruteForceConnectivity) {
  std::mt19937 rng(11);
  std::normal_distribution<float> g(0.0f, 0.01f);
  std::uniform_real_distribution<float> u(-0.2f, 0.2f);
  std::vector<Eigen::Vector3f> p;
  for (int b = 0; b < 4; ++b)
    for (int k = 0; k < 150; ++k) p.emplace_back(0.1f * static_cast<float>(b) + g(rng), g(rng), 0.5f + g(rng));
  for (int k = 0; k < 100; ++k) p.emplace_back(u(rng), u(rng), 0.5f + u(rng));
  p.emplace_back(std::nanf(""), 0.0f, 0.0f);
  const double tol = 0.012;
  const EuclideanClusters c = euclidean_clusters(p, tol);
  ASSERT_EQ(c.label.size(), p.size());
  EXPECT_EQ(c.label.back(), -1);
  const std::size_t n = p.size() - 1;
  std::size_t linked_apart = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      linked_apart += (p[i] - p[j]).norm() <= static_cast<float>(tol) && c.label[i] != c.label[j];
    }
  }
  EXPECT_EQ(linked_apart, 0u);
  // Components: points with the same label are connected (a BFS over the brute-force graph).
  std::vector<int> seen(n, -1);
  int components = 0;
  for (std::size_t s = 0; s < n; ++s) {
    if (seen[s] >= 0) continue;
    std::vector<std::size_t> stack{s};
    seen[s] = components;
    while (!stack.empty()) {
      const std::size_t i = stack.back();
      stack.pop_back();
      for (std::size_t j = 0; j < n; ++j) {
        if (seen[j] < 0 && (p[i] - p[j]).norm() <= static_cast<float>(tol)) {
          seen[j] = components;
          stack.push_back(j);
        }
      }
    }
    ++components;
  }
  EXPECT_EQ(static_cast<int>(c.size.size()), components);
  for (std::size_t k = 1; k < c.size.size(); ++k) EXPECT_GE(c.size[k - 1], c.size[k]);
  EXPECT_THROW(euclidean_clusters(p, 0.0), std::invalid_argument);
  EXPECT_TRUE(euclidean_clusters({}, 0.01).size.empty());
}

}  // namespace
}  // namespace cornfusion::leaf_postprocess
