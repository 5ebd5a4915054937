// Ranging library (cornfusion_ranging): exact predicates, Delaunay triangulation, 2D alpha shape and
// object ranging, on shapes with known answers. Randomness is seeded; statistical tolerances are
// derived in the comments, never tuned to a run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "cornfusion/ranging/alpha_shape.hpp"
#include "cornfusion/ranging/delaunay.hpp"
#include "cornfusion/ranging/object_range.hpp"
#include "cornfusion/ranging/predicates.hpp"

namespace cr = cornfusion::ranging;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// (i, j) -> (x0 + i h, y0 + j h) for the (i, j) that `keep` accepts, row by row.
template <class Keep>
std::vector<Vector2d> grid(int nx, int ny, double h, Keep keep, Vector2d origin = Vector2d::Zero()) {
  std::vector<Vector2d> p;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if (keep(i, j)) p.emplace_back(origin.x() + i * h, origin.y() + j * h);
  return p;
}
std::vector<Vector2d> full_grid(int nx, int ny, double h, Vector2d origin = Vector2d::Zero()) {
  return grid(nx, ny, h, [](int, int) { return true; }, origin);
}

/// Index of the input point equal to p (first), or kNoIndex.
std::size_t find_point(const std::vector<Vector2d>& points, const Vector2d& p) {
  for (std::size_t i = 0; i < points.size(); ++i)
    if (points[i] == p) return i;
  return cr::kNoIndex;
}

/// Convex hull area by the monotone chain (an independent check of the alpha = inf case).
double convex_hull_area(std::vector<Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Vector2d& a, const Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cr::orient2d_sign(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cr::orient2d_sign(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  double twice = 0.0;
  for (std::size_t i = 0; i + 1 < k; ++i) twice += h[i].x() * h[i + 1].y() - h[i + 1].x() * h[i].y();
  return 0.5 * twice;
}

double ring_area(const std::vector<Vector2d>& points, const std::vector<std::size_t>& ring) {
  double twice = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vector2d& a = points[ring[i]];
    const Vector2d& b = points[ring[(i + 1) % ring.size()]];
    twice += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * twice;
}

std::vector<Vector2d> uniform_disc(std::size_t n, double radius, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-radius, radius);
  std::vector<Vector2d> p;
  while (p.size() < n) {
    const Vector2d q(u(rng), u(rng));
    if (q.squaredNorm() < radius * radius) p.push_back(q);
  }
  return p;
}

// ---- predicates ------------------------------------------------------------------------------------

// Shewchuk's example: points one ulp apart near the line y = x, where naive evaluation gets signs wrong.
TEST(Predicates, OrientIsExactOneUlpFromALine) {
  const double ulp = std::nextafter(0.5, 1.0) - 0.5;
  const Vector2d b(12.0, 12.0), c(24.0, 24.0);
  for (int i = 0; i < 32; ++i) {
    for (int j = 0; j < 32; ++j) {
      const Vector2d a(0.5 + i * ulp, 0.5 + j * ulp);
      // orient(a, b, c) = 12 (a.y - a.x) exactly.
      EXPECT_EQ(cr::orient2d_sign(a, b, c), (j > i) - (j < i)) << i << " " << j;
    }
  }
}

TEST(Predicates, InCircleIsExactForCocircularPointsFarFromTheOrigin) {
  const Vector2d o(1e6, -3e5);
  const Vector2d a = o + Vector2d(1, 0), b = o + Vector2d(0, 1), c = o + Vector2d(-1, 0);
  const Vector2d d = o + Vector2d(0, -1);
  EXPECT_EQ(cr::incircle_sign(a, b, c, d), 0);
  EXPECT_EQ(cr::incircle_sign(a, b, c, Vector2d(d.x(), std::nextafter(d.y(), 0.0))), 1);
  EXPECT_EQ(cr::incircle_sign(a, b, c, Vector2d(d.x(), std::nextafter(d.y(), -1e9))), -1);
  EXPECT_EQ(cr::incircle_sign(c, b, a, o), -1);  // clockwise flips the sign
}

// ---- Delaunay --------------------------------------------------------------------------------------

void expect_delaunay(const std::vector<Vector2d>& p, const cr::DelaunayTriangulation& dt) {
  for (const auto& t : dt.triangles) {
    ASSERT_GT(cr::orient2d_sign(p[t[0]], p[t[1]], p[t[2]]), 0);
    for (std::size_t i = 0; i < p.size(); ++i)
      ASSERT_LE(cr::incircle_sign(p[t[0]], p[t[1]], p[t[2]], p[i]), 0) << "point " << i << " inside a circumcircle";
  }
}

TEST(Delaunay, RandomPointsHaveEmptyCircumcirclesAndCoverTheHull) {
  const std::vector<Vector2d> p = uniform_disc(400, 1.0, 11);
  const cr::DelaunayTriangulation dt = cr::delaunay_2d(p);
  expect_delaunay(p, dt);
  double area = 0.0;
  for (const auto& t : dt.triangles) area += 0.5 * ((p[t[1]] - p[t[0]]).x() * (p[t[2]] - p[t[0]]).y() -
                                                     (p[t[1]] - p[t[0]]).y() * (p[t[2]] - p[t[0]]).x());
  EXPECT_NEAR(area, convex_hull_area(p), 1e-12);
  EXPECT_EQ(dt.num_unique_points, 400u);
}

// A grid far from the origin: every cell is cocircular up to rounding, every test hits the exact path.
TEST(Delaunay, GridFarFromTheOriginIsValidAndComplete) {
  const std::vector<Vector2d> p = full_grid(30, 30, 0.01, Vector2d(1000.0, -500.0));
  const cr::DelaunayTriangulation dt = cr::delaunay_2d(p);
  expect_delaunay(p, dt);
  // Euler: 2n - h - 2 triangles, h = 116 points on the boundary (collinear ones included).
  EXPECT_EQ(dt.triangles.size(), 2u * 900u - 116u - 2u);
}

TEST(Delaunay, DuplicatesAreMergedIntoTheFirstAndNonFiniteSkipped) {
  std::vector<Vector2d> p = {{0, 0}, {1, 0}, {0, 1}, {1, 0}, {kNaN, 0}, {0, kInf}, {-0.0, 0.0}};
  const cr::DelaunayTriangulation dt = cr::delaunay_2d(p);
  EXPECT_EQ(dt.num_unique_points, 3u);
  EXPECT_EQ(dt.num_duplicate_points, 2u);
  EXPECT_EQ(dt.num_non_finite_points, 2u);
  EXPECT_EQ(dt.canonical_index, (std::vector<std::size_t>{0, 1, 2, 1, cr::kNoIndex, cr::kNoIndex, 0}));
  ASSERT_EQ(dt.triangles.size(), 1u);
  for (const std::size_t v : dt.triangles[0]) EXPECT_LT(v, 3u);
}

TEST(Delaunay, CollinearInputHasNoTriangleAndIsFlagged) {
  std::vector<Vector2d> p;
  for (int i = 0; i < 10; ++i) p.emplace_back(0.1 * i, 0.5 * (0.1 * i));  // halving is exact: on y = x / 2
  const cr::DelaunayTriangulation dt = cr::delaunay_2d(p);
  EXPECT_TRUE(dt.triangles.empty());
  EXPECT_TRUE(dt.collinear);
  EXPECT_EQ(dt.num_unique_points, 10u);
}

TEST(Delaunay, FewerThanThreePointsHaveNoTriangle) {
  EXPECT_TRUE(cr::delaunay_2d({}).triangles.empty());
  EXPECT_TRUE(cr::delaunay_2d({{0, 0}}).triangles.empty());
  const cr::DelaunayTriangulation two = cr::delaunay_2d({{0, 0}, {1, 1}, {1, 1}});
  EXPECT_TRUE(two.triangles.empty());
  EXPECT_FALSE(two.collinear);
  EXPECT_EQ(two.num_unique_points, 2u);
}

// A collinear prefix in sweep order (a whole grid column) followed by the rest.
TEST(Delaunay, LongCollinearPrefixThenOnePoint) {
  std::vector<Vector2d> p;
  for (int j = 0; j < 50; ++j) p.emplace_back(0.0, 0.02 * j);
  p.emplace_back(0.3, 0.5);
  const cr::DelaunayTriangulation dt = cr::delaunay_2d(p);
  EXPECT_EQ(dt.triangles.size(), 49u);
  expect_delaunay(p, dt);
}

// Small integer lattices: many duplicates, collinear runs and cocircular quadruples, all exact.
TEST(Delaunay, DegenerateLatticesAreValidTriangulations) {
  std::mt19937_64 rng(42);
  for (int round = 0; round < 40; ++round) {
    std::uniform_int_distribution<int> coord(0, 3 + round % 6);
    std::vector<Vector2d> p(5 + round * 3);
    for (auto& q : p) q = Vector2d(coord(rng), coord(rng));
    const cr::DelaunayTriangulation dt = cr::delaunay_2d(p);
    SCOPED_TRACE(round);
    expect_delaunay(p, dt);
    if (dt.collinear || dt.num_unique_points < 3) continue;
    double area = 0.0;
    std::set<std::size_t> used;
    for (const auto& t : dt.triangles) {
      area += 0.5 * ((p[t[1]] - p[t[0]]).x() * (p[t[2]] - p[t[0]]).y() - (p[t[1]] - p[t[0]]).y() * (p[t[2]] - p[t[0]]).x());
      used.insert(t.begin(), t.end());
    }
    EXPECT_EQ(area, convex_hull_area(p));  // integers: exact; with all triangles CCW, no overlap
    EXPECT_EQ(used.size(), dt.num_unique_points);
  }
}

// ---- alpha shape -----------------------------------------------------------------------------------

TEST(AlphaShape, SquareGridIsTheSquare) {
  const double h = 0.01;
  const std::vector<Vector2d> p = full_grid(11, 11, h);
  // Grid triangles have circumradius h / sqrt(2).
  const cr::AlphaShape s = cr::alpha_shape_2d(p, {1.0 * h});
  ASSERT_EQ(s.polygons.size(), 1u);
  EXPECT_TRUE(s.polygons[0].holes.empty());
  EXPECT_EQ(s.polygons[0].outer.size(), 40u);  // every boundary grid point, collinear ones included
  EXPECT_NEAR(s.area_m2, 100 * h * h, 1e-15);
  EXPECT_NEAR(ring_area(p, s.polygons[0].outer), 100 * h * h, 1e-15);  // counter-clockwise
  EXPECT_EQ(s.polygons[0].outer.front(), 0u);  // starts at its smallest index
  EXPECT_EQ(s.triangles.size(), 200u);
  const cr::AlphaShape too_small = cr::alpha_shape_2d(p, {0.5 * h});
  EXPECT_TRUE(too_small.polygons.empty());
  EXPECT_EQ(too_small.area_m2, 0.0);
  EXPECT_EQ(too_small.num_delaunay_triangles, 200u);
}

TEST(AlphaShape, LShapeKeepsTheNotchAtSmallAlphaAndFillsItAtLarge) {
  // L = [0,2]x[0,1] + [0,1]x[1,2] in units of h; convex hull adds the triangle (2,1),(1,1),(1,2).
  const double h = 0.05;
  const int n = 10;  // points per unit
  const auto in_l = [&](int i, int j) { return i <= n || j <= n; };
  const std::vector<Vector2d> p = grid(2 * n + 1, 2 * n + 1, h / n, in_l);
  // Small alpha (the spacing s; cells have circumradius s / sqrt(2)): the L plus the half cell at its
  // reflex corner, whose three points are as close as any cell's, so the corner's neighbours along
  // both edges are on the boundary and the corner itself is inside.
  const double s = h / n;
  const cr::AlphaShape small = cr::alpha_shape_2d(p, {s});
  ASSERT_EQ(small.polygons.size(), 1u);
  EXPECT_NEAR(small.area_m2, 3 * h * h + s * s / 2, 1e-14);
  const std::size_t notch = find_point(p, Vector2d(h, h));
  const std::vector<std::size_t> boundary = cr::boundary_vertices(small);
  EXPECT_FALSE(std::binary_search(boundary.begin(), boundary.end(), notch));
  for (const Vector2d& q : {Vector2d(h + s, h), Vector2d(h, h + s), Vector2d(2 * h, h), Vector2d(h, 2 * h)})
    EXPECT_TRUE(std::binary_search(boundary.begin(), boundary.end(), find_point(p, q))) << q.transpose();
  EXPECT_EQ(boundary.size(), 8u * n - 1);  // perimeter 8h in steps of s, less the corner point
  for (const double alpha : {10.0 * h, kInf}) {
    const cr::AlphaShape large = cr::alpha_shape_2d(p, {alpha});
    ASSERT_EQ(large.polygons.size(), 1u);
    EXPECT_NEAR(large.area_m2, 3.5 * h * h, 1e-14) << alpha;
    EXPECT_NEAR(large.area_m2, convex_hull_area(p), 1e-14);
    const std::vector<std::size_t> b = cr::boundary_vertices(large);
    EXPECT_FALSE(std::binary_search(b.begin(), b.end(), find_point(p, Vector2d(h + s, h))));
    EXPECT_TRUE(std::binary_search(b.begin(), b.end(), find_point(p, Vector2d(2 * h, h))));
  }
}

TEST(AlphaShape, SquareFrameHasOneClockwiseHole) {
  const double h = 0.01;
  // The 3 x 3 interior points of [3,7]^2 removed: a 4h x 4h hole whose corners are cut by half cells
  // (three points of a cell are as close as a full cell's), 16 - 4 / 2 = 14 h^2, ring of 12 points.
  const auto frame = [](int i, int j) { return !(i > 3 && i < 7 && j > 3 && j < 7); };
  const std::vector<Vector2d> p = grid(11, 11, h, frame);
  const cr::AlphaShape s = cr::alpha_shape_2d(p, {h});
  ASSERT_EQ(s.polygons.size(), 1u);
  ASSERT_EQ(s.polygons[0].holes.size(), 1u);
  EXPECT_EQ(s.polygons[0].holes[0].size(), 12u);
  EXPECT_NEAR(ring_area(p, s.polygons[0].holes[0]), -14 * h * h, 1e-15);
  EXPECT_NEAR(s.area_m2, 86 * h * h, 1e-15);
  EXPECT_NEAR(s.polygons[0].area_m2, 86 * h * h, 1e-15);
}

TEST(AlphaShape, RingOfRandomPointsHasAHole) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vector2d> p;
  while (p.size() < 3000) {
    const Vector2d q(u(rng), u(rng));
    if (q.norm() < 1.0 && q.norm() > 0.6) p.push_back(q);
  }
  // Density 3000 / (pi 0.64) ~ 1500 per unit area: an empty disc of radius 0.1 inside the annulus has
  // probability exp(-1500 pi 0.01) ~ 3e-21, so alpha = 0.1 closes the ring; the 0.6 hole stays.
  const cr::AlphaShape s = cr::alpha_shape_2d(p, {0.1});
  ASSERT_EQ(s.polygons.size(), 1u);
  ASSERT_EQ(s.polygons[0].holes.size(), 1u);
  EXPECT_LT(ring_area(p, s.polygons[0].holes[0]), -kPi * 0.36 * 0.9);
  EXPECT_LT(s.area_m2, kPi * 0.64);
}

// Hole touching the shell at one vertex (OGC form: shell + hole, both simple, sharing the vertex).
TEST(AlphaShape, HoleTouchingTheShellStaysAHole) {
  const auto keep = [](int i, int j) { return std::abs(i - 4) + std::abs(j - 2) >= 2; };
  const std::vector<Vector2d> p = grid(9, 9, 1.0, keep);
  const cr::AlphaShape s = cr::alpha_shape_2d(p, {0.8});  // cells: sqrt(2)/2; diamond's triangles >= 1
  ASSERT_EQ(s.polygons.size(), 1u);
  ASSERT_EQ(s.polygons[0].holes.size(), 1u);
  EXPECT_EQ(s.polygons[0].holes[0].size(), 8u);
  EXPECT_EQ(s.polygons[0].outer.size(), 32u);
  EXPECT_NEAR(s.area_m2, 64.0 - 8.0, 1e-12);
  const std::size_t touch = find_point(p, Vector2d(4, 0));
  EXPECT_EQ(std::count(s.polygons[0].outer.begin(), s.polygons[0].outer.end(), touch), 1);
  EXPECT_EQ(std::count(s.polygons[0].holes[0].begin(), s.polygons[0].holes[0].end(), touch), 1);
}

// Two triangles of a unit triangular lattice meeting at a vertex, mirrored through it: two
// polygons sharing the vertex, not one figure-of-eight ring. (Lattice triangles: circumradius
// 1/sqrt(3); the two 120 degree gaps at the vertex: 1.)
std::vector<Vector2d> lattice_bowtie() {
  std::vector<Vector2d> p;
  const double k = std::sqrt(3.0) / 2.0;
  for (int j = 0; j <= 4; ++j)
    for (int i = 0; i + j <= 4; ++i) p.emplace_back(i + 0.5 * j, k * j);
  const std::size_t half = p.size();
  for (std::size_t i = 0; i < half; ++i) p.emplace_back(8.0 - p[i].x(), -p[i].y());  // (4, 0) twice
  return p;
}

TEST(AlphaShape, ComponentsTouchingAtAVertexAreSeparatePolygons) {
  const std::vector<Vector2d> p = lattice_bowtie();
  const cr::AlphaShape s = cr::alpha_shape_2d(p, {0.8});
  EXPECT_EQ(s.num_duplicate_points, 1u);
  ASSERT_EQ(s.polygons.size(), 2u);
  const std::size_t shared = find_point(p, Vector2d(4, 0));
  for (const auto& polygon : s.polygons) {
    EXPECT_EQ(polygon.outer.size(), 12u);
    EXPECT_NEAR(polygon.area_m2, 4.0 * std::sqrt(3.0), 1e-12);
    EXPECT_TRUE(polygon.holes.empty());
    EXPECT_EQ(std::count(polygon.outer.begin(), polygon.outer.end(), shared), 1);
  }
  EXPECT_GE(s.polygons[0].area_m2, s.polygons[1].area_m2);
}

TEST(AlphaShape, IslandInsideAHoleIsItsOwnPolygon) {
  const auto keep = [](int i, int j) {
    const bool frame = !(i > 2 && i < 12 && j > 2 && j < 12);
    const bool island = i >= 6 && i <= 8 && j >= 6 && j <= 8;
    return frame || island;
  };
  const std::vector<Vector2d> p = grid(15, 15, 1.0, keep);
  const cr::AlphaShape s = cr::alpha_shape_2d(p, {0.8});
  ASSERT_EQ(s.polygons.size(), 2u);
  EXPECT_EQ(s.polygons[0].holes.size(), 1u);
  EXPECT_NEAR(s.polygons[0].area_m2, 14.0 * 14.0 - 10.0 * 10.0 + 4 * 0.5, 1e-12);  // hole corners: half cells
  EXPECT_NEAR(s.polygons[1].area_m2, 4.0, 1e-12);
  EXPECT_TRUE(s.polygons[1].holes.empty());
}

TEST(AlphaShape, InfiniteAlphaIsTheConvexHull) {
  const std::vector<Vector2d> p = uniform_disc(2000, 0.3, 21);
  const cr::AlphaShape s = cr::alpha_shape_2d(p, {kInf});
  ASSERT_EQ(s.polygons.size(), 1u);
  EXPECT_TRUE(s.polygons[0].holes.empty());
  EXPECT_NEAR(s.area_m2, convex_hull_area(p), 1e-12);
  EXPECT_EQ(s.triangles.size(), s.num_delaunay_triangles);
}

// Uniform points in a disc of radius r: the alpha shape lies inside the disc, and the missing area
// shrinks like n^(-2/3). Expected convex-hull deficit (Renyi-Sulanke 1963, smooth convex K):
//   E[A(K) - A(K_n)] ~ (2/3)^(1/3) Gamma(5/3) A^(2/3) (integral of curvature^(1/3) ds) n^(-2/3),
// for the disc 3.383 n^(-2/3) of pi r^2 (= E[hull vertices] / n by Efron's identity: 3.38 n^(1/3)).
// For finite alpha, a point is missed iff it lies in an empty disc of radius > alpha (lemma: a
// Delaunay triangle with circumradius > alpha has an empty circumdisc), which near the rim replaces
// the empty half-plane cap, of area (4/3) sqrt(2 r) s^(3/2) at depth s, by a lens of area
// (4/3) sqrt(2 rho) s^(3/2), 1/rho = 1/alpha + 1/r: the deficit scales by (r / rho)^(1/3).
// Tolerances: the mean over 4 seeds within [0.75, 1.25] of the hull asymptotics (the relative
// standard deviation of one hull deficit is ~ 0.8 n^(-1/6) ~ 0.15 at n = 20000, /2 for 4 seeds, so
// +-25% is 3.3 sigma), and for alpha = r / 4 within [0.5, 1.5] of the heuristic lens estimate.
TEST(AlphaShape, RandomDiscAreaApproachesPiRSquared) {
  const double r = 0.25;
  const std::size_t n = 20000;
  const double full = kPi * r * r;
  const double hull_expected = 3.383 * std::pow(static_cast<double>(n), -2.0 / 3.0);
  const double alpha = r / 4;
  const double rho = alpha * r / (alpha + r);
  const double alpha_expected = hull_expected * std::cbrt(r / rho);
  double hull_mean = 0.0, alpha_mean = 0.0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const std::vector<Vector2d> p = uniform_disc(n, r, 100 + seed);
    const double hull = cr::alpha_shape_2d(p, {kInf}).area_m2;
    const double shape = cr::alpha_shape_2d(p, {alpha}).area_m2;
    EXPECT_LT(hull, full);
    EXPECT_LE(shape, hull + 1e-15);
    hull_mean += (full - hull) / full / 4.0;
    alpha_mean += (full - shape) / full / 4.0;
  }
  EXPECT_GT(hull_mean, 0.75 * hull_expected);
  EXPECT_LT(hull_mean, 1.25 * hull_expected);
  EXPECT_GT(alpha_mean, 0.5 * alpha_expected);
  EXPECT_LT(alpha_mean, 1.5 * alpha_expected);
  // And it approaches: 16x the points, (1/16)^(2/3) = 0.157 of the deficit.
  const std::vector<Vector2d> sparse = uniform_disc(n / 16, r, 7);
  const double sparse_deficit = (full - cr::alpha_shape_2d(sparse, {alpha}).area_m2) / full;
  EXPECT_GT(sparse_deficit, 3.0 * alpha_mean);
}

// Rings on random degenerate inputs and alphas: simple, counter-clockwise shells and clockwise
// holes whose signed areas add up to the polygon's area; every boundary edge used once.
TEST(AlphaShape, RingsAreSimpleAndAddUpToTheArea) {
  std::mt19937_64 rng(7);
  for (int round = 0; round < 60; ++round) {
    std::uniform_int_distribution<int> coord(0, 12);
    std::vector<Vector2d> p(30 + 5 * round);
    for (auto& q : p) q = Vector2d(coord(rng), coord(rng));
    const double alpha = 0.6 + 0.05 * (round % 20);  // from below the cell radius to well above
    const cr::AlphaShape s = cr::alpha_shape_2d(p, {alpha});
    SCOPED_TRACE(round);
    double total = 0.0;
    for (const auto& polygon : s.polygons) {
      double sum = ring_area(p, polygon.outer);
      EXPECT_GT(sum, 0.0);
      for (const auto& hole : polygon.holes) {
        EXPECT_LT(ring_area(p, hole), 0.0);
        sum += ring_area(p, hole);
      }
      EXPECT_NEAR(sum, polygon.area_m2, 1e-9);
      total += polygon.area_m2;
      for (const auto* ring : [&] {
             std::vector<const std::vector<std::size_t>*> rings{&polygon.outer};
             for (const auto& h : polygon.holes) rings.push_back(&h);
             return rings;
           }()) {
        EXPECT_EQ(std::set<std::size_t>(ring->begin(), ring->end()).size(), ring->size()) << "ring repeats a vertex";
      }
    }
    EXPECT_NEAR(total, s.area_m2, 1e-9);
    // Boundary edges of the kept triangles (directed, without their reverse) == the ring edges.
    std::set<std::pair<std::size_t, std::size_t>> edges, ring_edges;
    for (const auto& t : s.triangles)
      for (int i = 0; i < 3; ++i) edges.emplace(t[i], t[(i + 1) % 3]);
    std::size_t num_boundary = 0;
    for (const auto& [a, b] : edges) num_boundary += edges.count({b, a}) == 0;
    for (const auto& polygon : s.polygons) {
      std::vector<std::vector<std::size_t>> rings = polygon.holes;
      rings.push_back(polygon.outer);
      for (const auto& ring : rings)
        for (std::size_t i = 0; i < ring.size(); ++i) {
          const std::pair<std::size_t, std::size_t> e{ring[i], ring[(i + 1) % ring.size()]};
          EXPECT_TRUE(edges.count(e) == 1 && edges.count({e.second, e.first}) == 0);
          ring_edges.insert(e);
        }
    }
    EXPECT_EQ(ring_edges.size(), num_boundary);
  }
}

TEST(AlphaShape, DegenerateInputsGiveAnEmptyShape) {
  EXPECT_TRUE(cr::alpha_shape_2d({}, {1.0}).polygons.empty());
  EXPECT_TRUE(cr::alpha_shape_2d({{0, 0}, {1, 1}}, {1.0}).polygons.empty());
  const cr::AlphaShape line = cr::alpha_shape_2d({{0, 0}, {1, 1}, {2, 2}, {3, 3}}, {kInf});
  EXPECT_TRUE(line.polygons.empty());
  EXPECT_TRUE(line.collinear);
  EXPECT_EQ(line.area_m2, 0.0);
}

TEST(AlphaShape, DuplicatesAndNonFiniteDoNotChangeTheShape) {
  std::vector<Vector2d> p = full_grid(5, 5, 0.1);
  const cr::AlphaShape clean = cr::alpha_shape_2d(p, {0.1});
  std::vector<Vector2d> noisy = p;
  noisy.push_back(p[7]);
  noisy.push_back({kNaN, 1.0});
  noisy.push_back(p[0]);
  const cr::AlphaShape s = cr::alpha_shape_2d(noisy, {0.1});
  EXPECT_EQ(s.num_duplicate_points, 2u);
  EXPECT_EQ(s.num_non_finite_points, 1u);
  EXPECT_EQ(s.area_m2, clean.area_m2);
  EXPECT_EQ(cr::boundary_vertices(s), cr::boundary_vertices(clean));  // rings use the first copies
  EXPECT_EQ(s.canonical_index[25], 7u);
  EXPECT_EQ(s.canonical_index[26], cr::kNoIndex);
}

TEST(AlphaShape, NonPositiveOrNaNAlphaThrows) {
  const std::vector<Vector2d> p = full_grid(3, 3, 1.0);
  EXPECT_THROW(cr::alpha_shape_2d(p, {0.0}), std::invalid_argument);
  EXPECT_THROW(cr::alpha_shape_2d(p, {-1.0}), std::invalid_argument);
  EXPECT_THROW(cr::alpha_shape_2d(p, {kNaN}), std::invalid_argument);
}

TEST(AlphaShape, CircumradiusOfARightTriangleIsHalfTheHypotenuse) {
  EXPECT_DOUBLE_EQ(cr::circumradius_m({0, 0}, {3, 0}, {0, 4}), 2.5);
  EXPECT_EQ(cr::circumradius_m({0, 0}, {1, 1}, {2, 2}), kInf);
}

// ---- object ranging --------------------------------------------------------------------------------

/// A flat, tilted "leaf": the diamond |s|/a + |t|/b <= 1 sampled on a (2N+1)^2 grid in the vertical
/// plane through `center` facing the origin (s along right, t up), pushed back along the normal by
/// `tilt` * s (its right half is farther away). Symmetric, so its centroid is `center`; its extremes
/// are the four tips, unique.
struct Diamond {
  Vector3d center;
  double a = 0.1, b = 0.05, tilt = 0.5;
  int n = 20;
  Vector3d normal() const { return Vector3d(center.x(), center.y(), 0.0).normalized(); }
  Vector3d right() const { return normal().cross(Vector3d::UnitZ()); }
  Vector3d at(double s, double t) const { return center + s * right() + t * Vector3d::UnitZ() + tilt * s * normal(); }
  std::vector<Vector3d> points() const {
    std::vector<Vector3d> p;
    for (int j = -n; j <= n; ++j)
      for (int i = -n; i <= n; ++i)
        if (std::abs(i) + std::abs(j) <= n) p.push_back(at(a * i / n, b * j / n));
    return p;
  }
  double alpha() const { return std::hypot(a / n, b / n); }  // > half a cell diagonal
};

cr::RangingOptions options_with_alpha(double alpha) {
  cr::RangingOptions o;
  o.alpha_radius_m = alpha;
  return o;
}

TEST(ObjectRange, DiamondLeafHasItsAnalyticMeanCentroidAndExtremes) {
  const Diamond d{Vector3d(0.6, 0.3, 0.2)};
  const std::vector<Vector3d> p = d.points();
  const cr::ObjectRange r = cr::range_object(p, options_with_alpha(d.alpha()));
  EXPECT_EQ(r.num_points_used, p.size());
  EXPECT_NEAR(r.mean_forward_distance_m, 0.6, 1e-12);
  EXPECT_TRUE(r.centroid_base_link_m.isApprox(d.center, 1e-12));
  EXPECT_NEAR(r.range_m, d.center.norm(), 1e-12);
  EXPECT_NEAR(r.lateral_m, 0.3, 1e-12);
  EXPECT_TRUE(r.plane.normal_base_link.isApprox(d.normal(), 1e-12));
  EXPECT_TRUE(r.plane.right_base_link.isApprox(d.right(), 1e-12));
  EXPECT_NEAR(r.hull.area_m2, 2 * d.a * d.b, 1e-12);  // projection removes the tilt
  EXPECT_FALSE(r.extremes_from_all_points);
  struct Case { const cr::HullExtreme& e; Vector3d expected; Vector2d uv; };
  for (const Case& c : {Case{r.right, d.at(d.a, 0), {d.a, 0}}, Case{r.left, d.at(-d.a, 0), {-d.a, 0}},
                        Case{r.top, d.at(0, d.b), {0, d.b}}, Case{r.bottom, d.at(0, -d.b), {0, -d.b}}}) {
    EXPECT_TRUE(c.e.point_base_link_m.isApprox(c.expected, 1e-12)) << c.e.point_base_link_m.transpose();
    EXPECT_NEAR(c.e.depth_m, c.expected.x(), 1e-12);
    EXPECT_TRUE(c.e.point_plane_m.isApprox(c.uv, 1e-9) || (c.e.point_plane_m - c.uv).norm() < 1e-12);
    EXPECT_EQ(p[c.e.index], c.e.point_base_link_m);
  }
  // The tilt puts the right tip farther than the left one.
  EXPECT_GT(r.right.depth_m, r.left.depth_m);
  // The message's hull ring: the diamond's boundary, 4 n points, counter-clockwise in (u, v).
  const std::vector<Vector2d> ring = cr::largest_outer_ring_plane_m(r);
  EXPECT_EQ(ring.size(), 4u * static_cast<std::size_t>(d.n));
  double twice = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) twice += ring[i].x() * ring[(i + 1) % ring.size()].y() - ring[(i + 1) % ring.size()].x() * ring[i].y();
  EXPECT_NEAR(0.5 * twice, 2 * d.a * d.b, 1e-12);
}

// The paper's measurement point 1 (Table 2: left -1.92 cm): a leaf beside and slightly ahead of the
// sensor extends behind the sensor plane; facing a plant on the left, "left" is backwards.
TEST(ObjectRange, LeafBesideTheSensorHasANegativeLeftDepth) {
  const Diamond d{Vector3d(0.1, 0.3, 0.0), 0.15, 0.05, 0.0, 10};
  const cr::ObjectRange r = cr::range_object(d.points(), options_with_alpha(d.alpha()));
  EXPECT_LT(r.left.depth_m, 0.0);
  EXPECT_NEAR(r.left.depth_m, 0.1 - 0.15 * 0.3 / std::hypot(0.1, 0.3), 1e-12);
  EXPECT_GT(r.right.depth_m, 0.1);
}

TEST(ObjectRange, DepthsAreRelativeToTheOrigin) {
  const Diamond d{Vector3d(0.6, 0.3, 0.2)};
  cr::RangingOptions o = options_with_alpha(d.alpha());
  o.origin_base_link_m = Vector3d(0.1, 0.0, 0.3);
  const cr::ObjectRange r = cr::range_object(d.points(), o);
  EXPECT_NEAR(r.mean_forward_distance_m, 0.5, 1e-12);
  EXPECT_NEAR(r.range_m, (d.center - o.origin_base_link_m).norm(), 1e-12);
  EXPECT_NEAR(r.top.depth_m, r.top.point_base_link_m.x() - 0.1, 1e-15);
}

/// Everything but positions and the plane point: what a rigid move of the scene must keep.
void expect_same_relative_result(const cr::ObjectRange& a, const cr::ObjectRange& b, double tol) {
  EXPECT_NEAR(a.mean_forward_distance_m, b.mean_forward_distance_m, tol);
  EXPECT_NEAR(a.range_m, b.range_m, tol);
  EXPECT_NEAR(a.lateral_m, b.lateral_m, tol);
  EXPECT_NEAR(a.hull.area_m2, b.hull.area_m2, tol);
  for (const auto& [ea, eb] : {std::pair{a.left, b.left}, {a.right, b.right}, {a.top, b.top}, {a.bottom, b.bottom}}) {
    EXPECT_EQ(ea.index, eb.index);
    EXPECT_NEAR(ea.depth_m, eb.depth_m, tol);
    EXPECT_TRUE((ea.point_plane_m - eb.point_plane_m).norm() < tol);
  }
}

TEST(ObjectRange, MovingObjectAndOriginTogetherChangesNothingRelative) {
  const Diamond d{Vector3d(0.6, 0.3, 0.2)};
  std::vector<Vector3d> p = d.points();
  const cr::ObjectRange before = cr::range_object(p, options_with_alpha(d.alpha()));
  const Vector3d shift(0.7, -0.4, 0.25);
  for (auto& q : p) q += shift;
  cr::RangingOptions o = options_with_alpha(d.alpha());
  o.origin_base_link_m = shift;
  const cr::ObjectRange after = cr::range_object(p, o);
  expect_same_relative_result(before, after, 1e-12);
}

// With the plane fixed by a plant axis, moving the object sideways changes only the lateral
// distance (and the range, by Pythagoras): mean distance, depths and the projected hull stay.
TEST(ObjectRange, TranslatingAlongYWithAFixedPlaneChangesLateralOnly) {
  const Diamond d{Vector3d(0.6, 0.3, 0.2)};
  cr::RangingOptions o = options_with_alpha(d.alpha());
  o.plant_axis_xy_base_link_m = Vector2d(0.6, 0.3);
  std::vector<Vector3d> p = d.points();
  const cr::ObjectRange before = cr::range_object(p, o);
  for (auto& q : p) q.y() += 0.2;
  const cr::ObjectRange after = cr::range_object(p, o);
  EXPECT_NEAR(after.lateral_m, before.lateral_m + 0.2, 1e-12);
  EXPECT_NEAR(after.range_m, std::hypot(0.6, 0.5, 0.2), 1e-12);
  EXPECT_NEAR(after.mean_forward_distance_m, before.mean_forward_distance_m, 1e-12);
  EXPECT_TRUE(after.plane.normal_base_link.isApprox(before.plane.normal_base_link, 1e-15));
  for (const auto& [ea, eb] : {std::pair{before.left, after.left}, {before.right, after.right},
                               {before.top, after.top}, {before.bottom, after.bottom}}) {
    EXPECT_EQ(ea.index, eb.index);
    EXPECT_NEAR(ea.depth_m, eb.depth_m, 1e-12);
    EXPECT_TRUE((ea.point_plane_m - eb.point_plane_m).norm() < 1e-12);
  }
  EXPECT_NEAR(after.hull.area_m2, before.hull.area_m2, 1e-12);
}

// Without a plant axis the plane follows the centroid; a sideways move still keeps the mean forward
// distance, and moves the lateral distance by exactly the shift.
TEST(ObjectRange, TranslatingAlongYKeepsTheMeanForwardDistance) {
  const Diamond d{Vector3d(0.6, 0.3, 0.2)};
  std::vector<Vector3d> p = d.points();
  const cr::ObjectRange before = cr::range_object(p, options_with_alpha(d.alpha()));
  for (auto& q : p) q.y() -= 0.5;
  const cr::ObjectRange after = cr::range_object(p, options_with_alpha(d.alpha()));
  EXPECT_NEAR(after.mean_forward_distance_m, before.mean_forward_distance_m, 1e-12);
  EXPECT_NEAR(after.lateral_m, before.lateral_m - 0.5, 1e-12);
  EXPECT_NEAR(after.top.depth_m, before.top.depth_m, 1e-12);  // the tips on the vertical axis stay
  EXPECT_NEAR(after.bottom.depth_m, before.bottom.depth_m, 1e-12);
}

TEST(ObjectRange, TranslatingAlongZChangesNothingButHeights) {
  const Diamond d{Vector3d(0.6, 0.3, 0.2)};
  std::vector<Vector3d> p = d.points();
  const cr::ObjectRange before = cr::range_object(p, options_with_alpha(d.alpha()));
  for (auto& q : p) q.z() += 0.3;
  const cr::ObjectRange after = cr::range_object(p, options_with_alpha(d.alpha()));
  EXPECT_NEAR(after.range_m, std::hypot(0.6, 0.3, 0.5), 1e-12);
  EXPECT_NEAR(after.centroid_base_link_m.z(), 0.5, 1e-12);
  EXPECT_NEAR(after.mean_forward_distance_m, before.mean_forward_distance_m, 1e-12);
  EXPECT_NEAR(after.lateral_m, before.lateral_m, 1e-12);
  EXPECT_NEAR(after.hull.area_m2, before.hull.area_m2, 1e-12);
  for (const auto& [ea, eb] : {std::pair{before.left, after.left}, {before.right, after.right},
                               {before.top, after.top}, {before.bottom, after.bottom}}) {
    EXPECT_EQ(ea.index, eb.index);
    EXPECT_NEAR(ea.depth_m, eb.depth_m, 1e-12);
  }
}

// Yawing the scene about the vertical through the origin turns the plane with it: range and the
// projected hull stay, the forward distances do not.
TEST(ObjectRange, YawAboutTheOriginKeepsRangeAndHull) {
  const Diamond d{Vector3d(0.6, 0.3, 0.2)};
  std::vector<Vector3d> p = d.points();
  const cr::ObjectRange before = cr::range_object(p, options_with_alpha(d.alpha()));
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(0.4, Vector3d::UnitZ()).toRotationMatrix();
  for (auto& q : p) q = yaw * q;
  const cr::ObjectRange after = cr::range_object(p, options_with_alpha(d.alpha()));
  EXPECT_NEAR(after.range_m, before.range_m, 1e-12);
  EXPECT_NEAR(after.hull.area_m2, before.hull.area_m2, 1e-12);
  for (const auto& [ea, eb] : {std::pair{before.left, after.left}, {before.right, after.right},
                               {before.top, after.top}, {before.bottom, after.bottom}}) {
    EXPECT_EQ(ea.index, eb.index);
    EXPECT_TRUE((ea.point_plane_m - eb.point_plane_m).norm() < 1e-12);
  }
  EXPECT_NEAR(after.mean_forward_distance_m, (yaw * d.center).x(), 1e-12);
}

TEST(ObjectRange, PointOrderDoesNotMatter) {
  const Diamond d{Vector3d(0.8, -0.3, 0.1)};
  const std::vector<Vector3d> p = d.points();
  std::vector<std::size_t> perm(p.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::mt19937_64 rng(3);
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<Vector3d> q(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) q[i] = p[perm[i]];
  const cr::ObjectRange a = cr::range_object(p, options_with_alpha(d.alpha()));
  const cr::ObjectRange b = cr::range_object(q, options_with_alpha(d.alpha()));
  EXPECT_NEAR(a.hull.area_m2, b.hull.area_m2, 1e-15);
  EXPECT_NEAR(a.mean_forward_distance_m, b.mean_forward_distance_m, 1e-15);
  EXPECT_EQ(a.left.point_base_link_m, b.left.point_base_link_m);
  EXPECT_EQ(a.right.point_base_link_m, b.right.point_base_link_m);
  EXPECT_EQ(a.top.point_base_link_m, b.top.point_base_link_m);
  EXPECT_EQ(a.bottom.point_base_link_m, b.bottom.point_base_link_m);
}

TEST(ObjectRange, OutlierOutsideTheAlphaShapeIsNotAnExtreme) {
  const Diamond d{Vector3d(0.6, 0.0, 0.2)};
  std::vector<Vector3d> p = d.points();
  p.push_back(d.at(0.0, 0.3));  // far above the top tip, alone
  const cr::ObjectRange r = cr::range_object(p, options_with_alpha(d.alpha()));
  EXPECT_NE(r.top.index, p.size() - 1);
  EXPECT_NEAR(r.top.point_base_link_m.z(), 0.2 + d.b, 1e-9);  // (the centroid moved up a little)
  EXPECT_EQ(r.num_points_used, p.size());                       // ...but it counts for the mean
  const cr::ObjectRange hull = cr::range_object(p, options_with_alpha(kInf));
  EXPECT_EQ(hull.top.index, p.size() - 1);
}

// Exact ties (a vertical edge facing right): the point nearest the sensor plane, then the smaller index.
TEST(ObjectRange, TiesGoToTheNearerPointThenTheSmallerIndex) {
  std::vector<Vector3d> p;
  for (int j = 0; j <= 10; ++j)
    for (int i = 0; i <= 10; ++i) p.emplace_back(0.5, 0.1 - 0.02 * i, 0.02 * j);  // i = 10: rightmost
  const std::size_t nearer = 10 + 11 * 3;  // i = 10, j = 3
  p[nearer].x() = 0.45;
  const cr::ObjectRange r = cr::range_object(p, options_with_alpha(0.02));
  EXPECT_EQ(r.right.index, nearer);
  EXPECT_NEAR(r.right.depth_m, 0.45, 1e-15);
  EXPECT_EQ(r.top.index, 11u * 10u);  // the whole top row ties at x = 0.5: smallest index
}

TEST(ObjectRange, CollinearStalkFallsBackToAllPoints) {
  std::vector<Vector3d> p;
  for (int k = 0; k < 8; ++k) p.emplace_back(0.7 + 0.001 * k, 0.3, -0.1 + 0.05 * k);  // one LiDAR column
  const cr::ObjectRange r = cr::range_object(p, options_with_alpha(0.05));
  EXPECT_TRUE(r.hull.polygons.empty());
  EXPECT_TRUE(r.extremes_from_all_points);
  EXPECT_EQ(r.top.index, 7u);
  EXPECT_EQ(r.bottom.index, 0u);
  EXPECT_NEAR(r.mean_forward_distance_m, 0.7035, 1e-12);
}

TEST(ObjectRange, EmptyOrAllNonFiniteInputGivesNoRange) {
  for (const std::vector<Vector3d>& p : {std::vector<Vector3d>{}, std::vector<Vector3d>{Vector3d(kNaN, 0, 0)}}) {
    const cr::ObjectRange r = cr::range_object(p, {});
    EXPECT_EQ(r.num_points_used, 0u);
    EXPECT_EQ(r.num_points_skipped, p.size());
    EXPECT_TRUE(std::isnan(r.mean_forward_distance_m));
    EXPECT_TRUE(std::isnan(r.range_m));
    EXPECT_EQ(r.left.index, cr::kNoIndex);
    EXPECT_EQ(r.top.index, cr::kNoIndex);
    EXPECT_TRUE(r.hull.polygons.empty());
    EXPECT_TRUE(cr::largest_outer_ring_plane_m(r).empty());
    EXPECT_EQ(r.points_plane_m.size(), p.size());
  }
}

TEST(ObjectRange, SinglePointIsEveryExtreme) {
  const cr::ObjectRange r = cr::range_object({Vector3d(kNaN, 1, 1), Vector3d(1.0, 2.0, 0.5)}, {});
  EXPECT_EQ(r.num_points_used, 1u);
  EXPECT_EQ(r.num_points_skipped, 1u);
  EXPECT_TRUE(r.extremes_from_all_points);
  for (const cr::HullExtreme& e : {r.left, r.right, r.top, r.bottom}) {
    EXPECT_EQ(e.index, 1u);
    EXPECT_EQ(e.depth_m, 1.0);
  }
  EXPECT_NEAR(r.range_m, std::sqrt(5.25), 1e-15);
  EXPECT_TRUE(std::isnan(r.points_plane_m[0].x()));
}

TEST(ObjectRange, PlantAxisSetsThePlaneNormal) {
  const Diamond d{Vector3d(0.6, 0.3, 0.2)};
  cr::RangingOptions o = options_with_alpha(d.alpha());
  o.origin_base_link_m = Vector3d(0.0, 0.1, 0.0);
  o.plant_axis_xy_base_link_m = Vector2d(0.5, 0.6);
  const cr::ObjectRange r = cr::range_object(d.points(), o);
  EXPECT_TRUE(r.plane.normal_base_link.isApprox(Vector3d(0.5, 0.5, 0.0).normalized(), 1e-15));
  EXPECT_TRUE(r.plane.right_base_link.isApprox(Vector3d(0.5, -0.5, 0.0).normalized(), 1e-15));
  EXPECT_TRUE(r.plane.point_base_link_m.isApprox(d.center, 1e-12));  // still through the centroid
}

TEST(ObjectRange, CentroidStraightAboveTheOriginFallsBackToForward) {
  const std::vector<Vector3d> p = {{0.01, 0, 1}, {-0.01, 0, 1}, {0, 0.01, 1.1}, {0, -0.01, 1.1}};
  const cr::ObjectRange r = cr::range_object(p, {});
  EXPECT_TRUE(r.plane.normal_fallback);
  EXPECT_EQ(r.plane.normal_base_link, Vector3d::UnitX());
  EXPECT_EQ(r.plane.right_base_link, -Vector3d::UnitY());
}

TEST(ObjectRange, StraightAheadRightIsMinusY) {
  const Diamond d{Vector3d(1.0, 0.0, 0.0)};
  const cr::ObjectRange r = cr::range_object(d.points(), options_with_alpha(d.alpha()));
  EXPECT_TRUE(r.plane.right_base_link.isApprox(-Vector3d::UnitY(), 1e-12));
  EXPECT_LT(r.right.point_base_link_m.y(), r.left.point_base_link_m.y());
}

TEST(ObjectRange, InvalidOptionsThrow) {
  const std::vector<Vector3d> p = {{1, 0, 0}};
  cr::RangingOptions o;
  o.alpha_radius_m = 0.0;
  EXPECT_THROW(cr::range_object(p, o), std::invalid_argument);
  o = {};
  o.origin_base_link_m.x() = kNaN;
  EXPECT_THROW(cr::range_object(p, o), std::invalid_argument);
  o = {};
  o.plant_axis_xy_base_link_m = Vector2d(kInf, 0);
  EXPECT_THROW(cr::range_object(p, o), std::invalid_argument);
  o = {};
  o.tie_tolerance_m = -1e-3;
  EXPECT_THROW(cr::range_object(p, o), std::invalid_argument);
}

}  // namespace
