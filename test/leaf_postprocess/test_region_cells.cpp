// Cell covers (region_cells.hpp): whatever they settle agrees with the exact intersection (seeded random
// pairs of expanded, non-convex fragments, both offset methods), and the edge cases: shared edges, holes,
// nesting, empty and oversized regions.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "cornfusion/leaf_postprocess/region.hpp"
#include "cornfusion/leaf_postprocess/region_cells.hpp"
#include "fixtures.hpp"

namespace cornfusion::leaf_postprocess {
namespace {

using test::kPi;
using test::rect;

/// A star-shaped, generally non-convex ring of n vertices about (cx, cy), radii in [0.3 r, r].
Contour star(std::mt19937& rng, double cx, double cy, double r, int n) {
  std::uniform_real_distribution<double> radius(0.3 * r, r);
  Contour c;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * kPi * k / n, q = radius(rng);
    c.emplace_back(static_cast<float>(cx + q * std::cos(a)), static_cast<float>(cy + q * std::sin(a)));
  }
  return c;
}

Contour reversed(Contour c) { return Contour(c.rbegin(), c.rend()); }

class CellCovers : public ::testing::TestWithParam<OffsetMethod> {};

TEST_P(CellCovers, WhatTheySettleAgreesWithTheExactIntersection) {
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> pos(0.0, 120.0), size(3.0, 30.0), radius(0.0, 8.0);
  std::uniform_int_distribution<int> vertices(3, 14);
  ExpansionOptions o;
  o.method = GetParam();
  o.point_spacing_px = 2.0;
  int settled_true = 0, settled_false = 0, undecided = 0;
  for (int k = 0; k < 300; ++k) {
    o.radius_px = radius(rng);
    const Region a = expand({star(rng, pos(rng), pos(rng), size(rng), vertices(rng))}, o);
    const Region b = expand({star(rng, pos(rng), pos(rng), size(rng), vertices(rng))}, o);
    const double area = area_px2(intersect(a, b));
    for (const double cell : {2.0, 4.0}) {
      const CellCover ca = cell_cover(a, cell), cb = cell_cover(b, cell);
      for (const double min_area : {0.0, 2.0}) {
        const std::optional<bool> s = overlap_exceeds(ca, cb, min_area);
        if (!s) {
          ++undecided;
          continue;
        }
        EXPECT_EQ(*s, area > min_area) << "pair " << k << ", cell " << cell << ", min " << min_area;
        ++(*s ? settled_true : settled_false);
      }
    }
  }
  EXPECT_GT(settled_true, 100);  // both answers and the fallback all occur
  EXPECT_GT(settled_false, 100);
  EXPECT_GT(undecided, 10);
}

INSTANTIATE_TEST_SUITE_P(Methods, CellCovers, ::testing::Values(OffsetMethod::kCircles, OffsetMethod::kExactOffset),
                         [](const ::testing::TestParamInfo<OffsetMethod>& i) { return std::string(to_string(i.param)); });

TEST(CellCoverCases, SquaresSharingAnEdgeOnACellSideAreLeftToIntersect) {
  const CellCover a = cell_cover(region_of({rect(0, 0, 10, 10)}), 2.0);
  const CellCover b = cell_cover(region_of({rect(10, 0, 10, 10)}), 2.0);
  EXPECT_EQ(compare_covers(a, b), CoverOverlap::kUndecided);
  EXPECT_FALSE(overlap_exceeds(a, b, 0.0).has_value());
}

TEST(CellCoverCases, SeparateNestedAndHoledRegions) {
  const CellCover big = cell_cover(region_of({rect(0, 0, 40, 40)}), 2.0);
  EXPECT_EQ(compare_covers(big, cell_cover(region_of({rect(50, 0, 10, 10)}), 2.0)), CoverOverlap::kDisjoint);
  EXPECT_EQ(compare_covers(big, cell_cover(region_of({rect(15, 15, 10, 10)}), 2.0)), CoverOverlap::kSharesInsideCell);
  EXPECT_EQ(overlap_exceeds(big, cell_cover(region_of({rect(15, 15, 10, 10)}), 2.0), 0.0), std::optional<bool>(true));
  // A ring with a hole (negative ring), and a square in the hole: nothing inside both.
  const Region holed{{rect(0, 0, 40, 40), reversed(rect(10, 10, 20, 20))}};
  ASSERT_NEAR(area_px2(holed), 1200.0, 1e-9);
  EXPECT_EQ(compare_covers(cell_cover(holed, 2.0), cell_cover(region_of({rect(15, 15, 10, 10)}), 2.0)),
            CoverOverlap::kDisjoint);
}

TEST(CellCoverCases, EmptyOversizedAndInvalid) {
  const CellCover empty = cell_cover(Region{}, 2.0);
  const CellCover square = cell_cover(region_of({rect(0, 0, 10, 10)}), 2.0);
  EXPECT_EQ(compare_covers(empty, square), CoverOverlap::kDisjoint);
  EXPECT_EQ(overlap_exceeds(empty, square, 0.0), std::optional<bool>(false));
  const CellCover huge = cell_cover(region_of({rect(0, 0, 1e5, 1e5)}), 2.0);
  EXPECT_TRUE(huge.too_large);
  EXPECT_FALSE(overlap_exceeds(huge, square, 0.0).has_value());
  EXPECT_THROW(cell_cover(Region{}, 0.0), std::invalid_argument);
  EXPECT_THROW(compare_covers(square, cell_cover(Region{}, 4.0)), std::invalid_argument);
}

}  // namespace
}  // namespace cornfusion::leaf_postprocess
