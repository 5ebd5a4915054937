// The expansion of paper 2.2 (region.hpp), parameterised over the two offset methods: analytic areas
// within the arc tolerance, degenerate and huge contours, and the convergence of the paper's circles to
// the exact offset as the points get denser.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "cornfusion/leaf_postprocess/error.hpp"
#include "cornfusion/leaf_postprocess/region.hpp"
#include "fixtures.hpp"

namespace cornfusion::leaf_postprocess {
namespace {

using test::kPi;
using test::rect;

constexpr double kTol = 0.05;      // arc tolerance [px]
constexpr double kSpacing = 0.5;   // circles: point spacing [px]

ExpansionOptions options(OffsetMethod m, double r) {
  ExpansionOptions o;
  o.method = m;
  o.radius_px = r;
  o.point_spacing_px = kSpacing;
  o.arc_tolerance_px = kTol;
  return o;
}

/// How far below the exact offset's area a method may be for a contour of `perimeter` [px] at radius r:
/// its outline stays within the arc tolerance of the exact outline (polygonised arcs and circles have
/// their vertices on the true circle), and for the circles also within the scallop sagitta
/// r - sqrt(r^2 - s^2 / 4) between two points; the outline is at most perimeter + 2 pi r long (convex
/// parts); plus the 1/1024 px grid along it.
double deficit_bound(OffsetMethod m, double perimeter, double r) {
  const double scallop = m == OffsetMethod::kCircles ? r - std::sqrt(r * r - kSpacing * kSpacing / 4.0) : 0.0;
  const double outline = perimeter + 2.0 * kPi * r;
  return outline * (kTol + scallop + 2.0 / 1024.0);
}

class LeafExpansion : public ::testing::TestWithParam<OffsetMethod> {};

TEST_P(LeafExpansion, SquareAreaIsTheMinkowskiSumWithinTheArcTolerance) {
  const double a = 30.0, r = 7.0;
  const double exact = a * a + 4.0 * a * r + kPi * r * r;
  const double area = area_px2(expand({rect(10, 20, a, a)}, options(GetParam(), r)));
  EXPECT_LE(area, exact + 2.0 * (4.0 * a + 2.0 * kPi * r) / 1024.0);
  EXPECT_GE(area, exact - deficit_bound(GetParam(), 4.0 * a, r));
}

TEST_P(LeafExpansion, ZeroRadiusGivesTheFill) {
  const Region r = expand({rect(0, 0, 10, 5)}, options(GetParam(), 0.0));
  EXPECT_NEAR(area_px2(r), 50.0, 1e-6);
}

TEST_P(LeafExpansion, EmptyInputGivesAnEmptyRegion) {
  EXPECT_TRUE(expand({}, options(GetParam(), 5.0)).empty());
  EXPECT_TRUE(expand({Contour{}}, options(GetParam(), 5.0)).empty());
  EXPECT_EQ(area_px2(Region{}), 0.0);
}

TEST_P(LeafExpansion, SinglePointExpandsToADisc) {
  const double r = 6.0;
  const double area = area_px2(expand({Contour{{100.0f, 50.0f}}}, options(GetParam(), r)));
  EXPECT_LE(area, kPi * r * r + 1e-3);
  EXPECT_GE(area, kPi * r * r - deficit_bound(GetParam(), 0.0, r));
}

TEST_P(LeafExpansion, SegmentExpandsToACapsule) {
  const double r = 4.0, len = 20.0;
  const Contour segment{{0.0f, 0.0f}, {static_cast<float>(len), 0.0f}};
  const double exact = 2.0 * r * len + kPi * r * r;
  const double area = area_px2(expand({segment}, options(GetParam(), r)));
  EXPECT_LE(area, exact + 1e-2);
  EXPECT_GE(area, exact - deficit_bound(GetParam(), 2.0 * len, r));
}

// Two squares meeting at one corner (a bow tie traced as one ring) and a ring that touches itself along
// an edge: the expansion is the union of the parts' expansions.
TEST_P(LeafExpansion, SelfTouchingContoursExpandAsTheirParts) {
  const double r = 3.0;
  const Contour bowtie{{0, 0}, {10, 0}, {10, 10}, {20, 10}, {20, 20}, {10, 20}, {10, 10}, {0, 10}};
  const Region whole = expand({bowtie}, options(GetParam(), r));
  const Region parts = unite({expand({rect(0, 0, 10, 10)}, options(GetParam(), r)),
                              expand({rect(10, 10, 10, 10)}, options(GetParam(), r))});
  EXPECT_NEAR(area_px2(whole), area_px2(parts), deficit_bound(GetParam(), 80.0, r));
  EXPECT_EQ(area_px2(region_of({bowtie})), 200.0);
  // A square whose ring doubles back along a segment into its own interior (a zero-width slit).
  const Contour slit{{0, 0}, {30, 0}, {30, 30}, {0, 30}, {0, 15}, {15, 15}, {0, 15}};
  EXPECT_NEAR(area_px2(region_of({slit})), 900.0, 1e-6);
  const double square = 900.0 + 4.0 * 30.0 * r + kPi * r * r;
  const double grown = area_px2(expand({slit}, options(GetParam(), r)));
  EXPECT_LE(grown, square + 1e-2);
  EXPECT_GE(grown, square - deficit_bound(GetParam(), 120.0, r));
}

// Huge in extent (a 2000-gon of radius 1e4 px, 15 times a camera image: the circles would exceed
// max_circles, so their spacing is widened) and in vertex count (10000 vertices 0.1 px apart); a vertex
// beyond the 1e6 px limit is refused.
TEST_P(LeafExpansion, HugeContoursAreHandled) {
  const double r = 10.0;
  ExpansionOptions o = options(GetParam(), r);
  o.point_spacing_px = 2.0;
  o.max_circles = 5000;
  {
    const Contour big = test::ngon(0.0, 0.0, 1.0e4, 2000);
    ExpansionStats stats;
    const Region g = expand({big}, o, &stats);
    const double fill = area_px2(region_of({big}));
    const double outline = test::perimeter(big) + 2.0 * kPi * r;
    const double exact = fill + test::perimeter(big) * r + kPi * r * r;
    EXPECT_LE(area_px2(g), exact + outline * 2.0 / 1024.0);
    if (GetParam() == OffsetMethod::kCircles) {
      EXPECT_TRUE(stats.spacing_widened);
      EXPECT_LE(stats.circles, o.max_circles);
      EXPECT_GT(area_px2(g), fill);
    } else {
      EXPECT_GE(area_px2(g), exact - outline * (kTol + 2.0 / 1024.0));
    }
  }
  {
    const Contour dense = test::ngon(400.0, 300.0, 10000 * 0.1 / (2.0 * kPi), 10000);
    const double fill = area_px2(region_of({dense}));
    const double exact = fill + test::perimeter(dense) * r + kPi * r * r;
    const double area = area_px2(expand({dense}, o));
    EXPECT_LE(area, exact + 1.0);
    EXPECT_GE(area, exact - deficit_bound(GetParam(), test::perimeter(dense), r) - 1.0);
  }
  const Contour too_far{{0, 0}, {2.0e6f, 0}, {0, 10}};
  try {
    expand({too_far}, o);
    FAIL() << "no exception";
  } catch (const PostprocessError& e) {
    EXPECT_EQ(e.code(), PostprocessErrorCode::kBadContour);
  }
}

TEST_P(LeafExpansion, NonFiniteVertexIsABadContour) {
  const Contour bad{{0, 0}, {std::nanf(""), 1}, {1, 1}};
  try {
    expand({bad}, options(GetParam(), 2.0));
    FAIL() << "no exception";
  } catch (const PostprocessError& e) {
    EXPECT_EQ(e.code(), PostprocessErrorCode::kBadContour);
    EXPECT_STREQ(to_string(e.code()), "bad_contour");
  }
}

TEST_P(LeafExpansion, InvalidOptionsThrow) {
  ExpansionOptions o = options(GetParam(), -1.0);
  EXPECT_THROW(expand({rect(0, 0, 1, 1)}, o), std::invalid_argument);
  o = options(GetParam(), 1.0);
  o.point_spacing_px = 0.0;
  EXPECT_THROW(expand({rect(0, 0, 1, 1)}, o), std::invalid_argument);
  o = options(GetParam(), 1.0);
  o.arc_tolerance_px = std::nan("");
  EXPECT_THROW(expand({rect(0, 0, 1, 1)}, o), std::invalid_argument);
}

// Expanding, then shrinking by the same radius gives a convex polygon back (the closing of a convex set).
TEST_P(LeafExpansion, ShrinkUndoesTheExpansionOfAConvexPolygon) {
  const Contour hex = test::ngon(50, 50, 20, 6);
  const double r = 5.0;
  const Region closed = shrink(expand({hex}, options(GetParam(), r)), r, kTol);
  const double fill = area_px2(region_of({hex}));
  EXPECT_NEAR(area_px2(closed), fill, deficit_bound(GetParam(), test::perimeter(hex), r) + 0.1);
  EXPECT_NEAR(area_px2(intersect(closed, region_of({hex}))), area_px2(closed), 0.2);
}

INSTANTIATE_TEST_SUITE_P(Methods, LeafExpansion, ::testing::Values(OffsetMethod::kCircles, OffsetMethod::kExactOffset),
                         [](const ::testing::TestParamInfo<OffsetMethod>& i) { return std::string(to_string(i.param)); });

/// The largest gap d (bisected to 1e-3 px) at which the expansions of two facing rectangles, their
/// facing edges turned by `deg`, still overlap.
double critical_gap(const ExpansionOptions& o, double deg) {
  const auto overlap = [&](double d) {
    const Contour a = test::rotated(rect(0, 0, 40, 23), deg, 20, 23);
    const Contour b = test::rotated(rect(0, 23 + d, 40, 23), deg, 20, 23);
    return area_px2(intersect(expand({a}, o), expand({b}, o))) > 0.0;
  };
  double lo = 0.0, hi = 2.0 * o.radius_px + 1.0;
  while (hi - lo > 1e-3) {
    const double mid = 0.5 * (lo + hi);
    (overlap(mid) ? lo : hi) = mid;
  }
  return lo;
}

// The paper's construction converges to the exact offset as the points get denser: its outline lies
// within the scallop sagitta r - sqrt(r^2 - s^2 / 4) ~ s^2 / (8 r) (plus the arc tolerance of the
// polygonised circles) inside the exact one, so the area deficit falls with s to the polygonisation floor;
// it never merges beyond 2 r, and its merge threshold d* (best-aligned circles) is within 2 sagittas.
TEST(LeafExpansionConvergence, CirclesConvergeToTheExactOffsetAsPointsGetDenser) {
  const double r = 6.0, deg = 17.0, tol = 0.01;
  const Contour leaf = test::rotated(test::ngon(0, 0, 25, 7), 5.0, 0, 0);
  const double outline = test::perimeter(leaf) + 2.0 * kPi * r;
  ExpansionOptions exact;
  exact.method = OffsetMethod::kExactOffset;
  exact.radius_px = r;
  exact.arc_tolerance_px = tol;
  const double exact_area = area_px2(expand({leaf}, exact));
  const double exact_gap = critical_gap(exact, deg);
  EXPECT_NEAR(exact_gap, 2.0 * r, 2e-3);
  std::printf("  spacing s [px]  area deficit [px^2]  bound [px^2]  merge gap d* [px]  2r - d* [px]\n");
  double last_deficit = 1e300;
  for (const double s : {8.0, 4.0, 2.0, 1.0, 0.5, 0.25, 0.125}) {
    ExpansionOptions c = exact;
    c.method = OffsetMethod::kCircles;
    c.point_spacing_px = s;
    const double deficit = exact_area - area_px2(expand({leaf}, c));
    const double sag = r - std::sqrt(r * r - s * s / 4.0);
    const double bound = outline * (sag + tol + 2.0 / 1024.0);
    const double gap = critical_gap(c, deg);
    std::printf("  %14.3f  %19.4f  %12.4f  %17.4f  %12.4f\n", s, deficit, bound, gap, 2.0 * r - gap);
    EXPECT_GE(deficit, -outline * 2.0 / 1024.0) << s;  // never beyond the exact offset (up to the grid)
    EXPECT_LE(deficit, bound) << s;
    EXPECT_LE(deficit, last_deficit) << s;
    EXPECT_GE(2.0 * r - gap, -2e-3) << s;
    EXPECT_LE(2.0 * r - gap, 2.0 * (sag + tol) + 2e-3) << s;
    last_deficit = deficit;
  }
  EXPECT_LE(last_deficit, outline * tol);  // the floor: the circles' own polygonisation
}

}  // namespace
}  // namespace cornfusion::leaf_postprocess
