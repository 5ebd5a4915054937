// DBSCAN (cornfusion/stalks/dbscan.hpp): the definitions of core / border / noise, the closed ball,
// the tie rule, the numbering, invariance, bad input. scikit-learn agreement: test_dbscan_sklearn.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <vector>

#include "cornfusion/stalks/dbscan.hpp"
#include "cornfusion/stalks/error.hpp"

namespace st = cornfusion::stalks;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

std::vector<Vector2d> line_2d(const std::vector<double>& xs) {
  std::vector<Vector2d> out;
  for (double x : xs) out.emplace_back(x, 0.0);
  return out;
}

/// Brute-force DBSCAN core flags: |N(p)| >= min_points with the closed ball.
template <typename V>
std::vector<bool> brute_core(const std::vector<V>& pts, double eps, int min_points) {
  std::vector<bool> core(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    int n = 0;
    for (const auto& q : pts) n += (pts[i] - q).squaredNorm() <= eps * eps ? 1 : 0;
    core[i] = n >= min_points;
  }
  return core;
}

}  // namespace

TEST(Dbscan, EmptyInputGivesNoClusters) {
  const st::DbscanResult r = st::dbscan(std::vector<Vector3d>{}, st::DbscanParams{});
  EXPECT_EQ(r.num_clusters, 0);
  EXPECT_TRUE(r.labels.empty());
  EXPECT_EQ(r.num_noise, 0u);
}

TEST(Dbscan, MinPointsCountsThePointItself) {
  // A lone point is core with min_points 1 (its ball holds itself), noise with 2.
  const std::vector<Vector2d> one = {Vector2d(0.3, 0.4)};
  EXPECT_EQ(st::dbscan(one, {0.01, 1}).num_clusters, 1);
  EXPECT_EQ(st::dbscan(one, {0.01, 2}).kinds[0], st::PointKind::kNoise);
  // Two points 0.005 apart, min_points 2: both core.
  const st::DbscanResult r = st::dbscan(line_2d({0.0, 0.005}), {0.01, 2});
  EXPECT_EQ(r.num_core, 2u);
  EXPECT_EQ(r.num_clusters, 1);
}

TEST(Dbscan, BallIsClosedAtExactlyEps) {
  // Distances exactly representable: 0.25 apart, eps 0.25 (squared 0.0625 exactly).
  const auto pts = line_2d({0.0, 0.25, 0.5});
  const st::DbscanResult closed = st::dbscan(pts, {0.25, 3});
  EXPECT_EQ(closed.kinds[1], st::PointKind::kCore);  // its ball holds all three
  EXPECT_EQ(closed.kinds[0], st::PointKind::kBorder);
  EXPECT_EQ(closed.kinds[2], st::PointKind::kBorder);
  const st::DbscanResult below = st::dbscan(pts, {std::nextafter(0.25, 0.0), 3});
  EXPECT_EQ(below.num_core, 0u);
  EXPECT_EQ(below.num_noise, 3u);
}

TEST(Dbscan, CoreBorderNoiseAsDefined) {
  // Cores at 0..0.04 (5 points, 0.01 apart, min_points 3), a border point 0.05, noise at 0.5.
  const auto pts = line_2d({0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.5});
  const st::DbscanResult r = st::dbscan(pts, {0.0101, 3});
  const std::vector<bool> core = brute_core(pts, 0.0101, 3);
  for (std::size_t i = 0; i < pts.size(); ++i) EXPECT_EQ(r.kinds[i] == st::PointKind::kCore, core[i]) << i;
  EXPECT_EQ(r.kinds[5], st::PointKind::kBorder);
  EXPECT_EQ(r.labels[5], 0);
  EXPECT_EQ(r.kinds[6], st::PointKind::kNoise);
  EXPECT_EQ(r.labels[6], st::DbscanResult::kNoise);
  EXPECT_EQ(r.num_core + r.num_border + r.num_noise, pts.size());
}

TEST(Dbscan, DuplicatesCountAsNeighbours) {
  const std::vector<Vector3d> pts(3, Vector3d(1.0, 2.0, 3.0));
  EXPECT_EQ(st::dbscan(pts, {0.01, 3}).num_core, 3u);
  EXPECT_EQ(st::dbscan(pts, {0.01, 4}).num_core, 0u);
}

TEST(Dbscan, BorderTieGoesToTheClusterWithTheSmallerSeed) {
  // Two groups at +-[0.10, 0.14] and a point at 0 with exactly one point of each group in its ball
  // (eps 0.1, ties included): 3 < min_points 4, so it is a border point of both clusters. It joins
  // the cluster seeded first, the one holding the smaller core index, whichever side that is.
  std::vector<double> left, right;
  for (int k = 0; k < 5; ++k) {
    left.push_back(-0.1 - 0.01 * k);
    right.push_back(0.1 + 0.01 * k);
  }
  for (bool right_first : {false, true}) {
    std::vector<double> xs = right_first ? right : left;
    const auto& other = right_first ? left : right;
    xs.insert(xs.end(), other.begin(), other.end());
    xs.push_back(0.0);
    const st::DbscanResult r = st::dbscan(line_2d(xs), {0.1, 4});
    ASSERT_EQ(r.num_clusters, 2);
    EXPECT_EQ(r.labels[0], 0);
    EXPECT_EQ(r.labels[5], 1);
    EXPECT_EQ(r.kinds.back(), st::PointKind::kBorder);
    EXPECT_EQ(r.labels.back(), 0) << (right_first ? "right" : "left") << " group first";
  }
}

TEST(Dbscan, ClustersNumberedBySmallestCoreIndex) {
  // Index 0 is noise; the first core is index 1 (right group), then the left group.
  const auto pts = line_2d({5.0, 1.0, 1.001, 1.002, -1.0, -1.001, -1.002});
  const st::DbscanResult r = st::dbscan(pts, {0.01, 3});
  EXPECT_EQ(r.labels, (std::vector<int>{-1, 0, 0, 0, 1, 1, 1}));
}

TEST(Dbscan, PermutationKeepsCorePartitionAndNoise) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 0.02);
  std::vector<Vector3d> pts;
  for (int c = 0; c < 4; ++c) {
    for (int k = 0; k < 150; ++k) pts.emplace_back(0.2 * c + g(rng), g(rng), g(rng));
  }
  std::uniform_real_distribution<double> u(-0.2, 0.8);
  for (int k = 0; k < 60; ++k) pts.emplace_back(u(rng), u(rng), u(rng));
  const st::DbscanParams params{0.012, 6};
  const st::DbscanResult a = st::dbscan(pts, params);
  std::vector<std::size_t> perm(pts.size());
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  std::shuffle(perm.begin(), perm.end(), rng);
  std::vector<Vector3d> shuffled;
  for (std::size_t i : perm) shuffled.push_back(pts[i]);
  const st::DbscanResult b = st::dbscan(shuffled, params);
  ASSERT_EQ(a.num_clusters, b.num_clusters);
  EXPECT_EQ(a.num_core, b.num_core);
  EXPECT_EQ(a.num_noise, b.num_noise);
  std::map<int, int> a_to_b;
  for (std::size_t k = 0; k < perm.size(); ++k) {
    const std::size_t i = perm[k];
    EXPECT_EQ(a.kinds[i], b.kinds[k]);
    if (a.kinds[i] != st::PointKind::kCore) continue;
    const auto [it, inserted] = a_to_b.emplace(a.labels[i], b.labels[k]);
    EXPECT_EQ(it->second, b.labels[k]) << "core point " << i << " changed cluster";
  }
  EXPECT_EQ(a_to_b.size(), static_cast<std::size_t>(a.num_clusters));
}

TEST(Dbscan, KdTreeMatchesBruteForceCoreFlags) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 0.1);
  std::vector<Vector2d> pts;
  for (int k = 0; k < 3000; ++k) pts.emplace_back(u(rng), u(rng));
  for (int min_points : {1, 4, 9, 20}) {
    const st::DbscanResult r = st::dbscan(pts, {0.004, min_points});
    const std::vector<bool> core = brute_core(pts, 0.004, min_points);
    for (std::size_t i = 0; i < pts.size(); ++i) ASSERT_EQ(r.kinds[i] == st::PointKind::kCore, core[i]) << i;
  }
}

TEST(Dbscan, NonFinitePointThrows) {
  std::vector<Vector3d> pts = {Vector3d::Zero(), Vector3d(std::nan(""), 0.0, 0.0)};
  try {
    st::dbscan(pts, {});
    FAIL() << "no exception";
  } catch (const st::StalksError& e) {
    EXPECT_EQ(e.code(), st::StalksErrorCode::kNonFinitePoint);
    EXPECT_NE(std::string(e.what()).find("point 1"), std::string::npos) << e.what();
  }
}

TEST(Dbscan, InvalidParametersThrow) {
  const std::vector<Vector2d> pts = {Vector2d::Zero()};
  for (const st::DbscanParams p : {st::DbscanParams{0.0, 20}, st::DbscanParams{-1.0, 20},
                                   st::DbscanParams{std::nan(""), 20}, st::DbscanParams{1e-200, 20},
                                   st::DbscanParams{std::numeric_limits<double>::infinity(), 20},
                                   st::DbscanParams{0.01, 0}}) {
    try {
      st::dbscan(pts, p);
      ADD_FAILURE() << "no exception for eps " << p.eps_m << " min_points " << p.min_points;
    } catch (const st::StalksError& e) {
      EXPECT_EQ(e.code(), st::StalksErrorCode::kInvalidParameter);
    }
  }
}

TEST(Dbscan, KDistanceIsTheDistanceToTheKthPointItselfFirst) {
  const auto pts = line_2d({0.0, 0.1, 0.3, 0.6});
  EXPECT_EQ(st::k_distances_m(pts, 1), (std::vector<double>{0.0, 0.0, 0.0, 0.0}));
  const std::vector<double> d2 = st::k_distances_m(pts, 2);
  EXPECT_DOUBLE_EQ(d2[0], 0.1);
  EXPECT_DOUBLE_EQ(d2[2], 0.2);
  EXPECT_DOUBLE_EQ(d2[3], 0.3);
  // k larger than the set: the farthest point.
  EXPECT_DOUBLE_EQ(st::k_distances_m(pts, 10)[0], 0.6);
  // The k-distance is the smallest eps making the point core with min_points = k.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vector3d> cloud;
  for (int k = 0; k < 500; ++k) cloud.emplace_back(u(rng), u(rng), u(rng));
  const std::vector<double> kd = st::k_distances_m(cloud, 8);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(st::dbscan(cloud, {kd[i] * (1.0 + 1e-12), 8}).kinds[i], st::PointKind::kCore);
    EXPECT_NE(st::dbscan(cloud, {kd[i] * (1.0 - 1e-12), 8}).kinds[i], st::PointKind::kCore);
  }
  EXPECT_THROW(st::k_distances_m(pts, 0), st::StalksError);
}
