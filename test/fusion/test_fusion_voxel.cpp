// Depth downsampling (voxel_nearest.hpp): against a brute-force reference (both search modes),
// against PCL's VoxelGrid (same voxels, same centroids), and the input edge cases.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <tuple>
#include <vector>

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "cornfusion/fusion/voxel_nearest.hpp"

namespace cf = cornfusion::fusion;
using Eigen::Vector3d;

namespace {

/// Points clustered like a depth-camera leaf patch: a curved sheet with noise, seeded.
std::vector<Vector3d> sheet_points(unsigned seed, std::size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  std::normal_distribution<double> noise(0.0, 0.002);
  std::vector<Vector3d> pts;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = u(rng), b = u(rng);
    pts.emplace_back(1.0 + 0.8 * a * a + noise(rng), a, 0.3 + b + noise(rng));
  }
  return pts;
}

using Key = std::tuple<long, long, long>;
Key key_of(const Vector3d& p, double leaf) {
  return {static_cast<long>(std::floor(p.x() / leaf)), static_cast<long>(std::floor(p.y() / leaf)),
          static_cast<long>(std::floor(p.z() / leaf))};
}

/// Brute force: voxels by std::map, centroid in input order, nearest by scanning every candidate.
struct Reference {
  std::vector<std::size_t> indices;
  std::vector<Vector3d> centroids;
  std::vector<std::size_t> nearest_per_voxel;
};
Reference brute_force(const std::vector<Vector3d>& pts, double leaf, bool global) {
  std::map<Key, std::vector<std::size_t>> voxels;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (pts[i].allFinite()) voxels[key_of(pts[i], leaf)].push_back(i);
  }
  Reference ref;
  std::vector<char> taken(pts.size(), 0);
  for (const auto& [key, members] : voxels) {
    Vector3d sum = Vector3d::Zero();
    for (std::size_t i : members) sum += pts[i];
    const Vector3d c = sum / static_cast<double>(members.size());
    ref.centroids.push_back(c);
    std::size_t best = 0;
    double best_d2 = std::numeric_limits<double>::infinity();
    auto consider = [&](std::size_t i) {
      const double d2 = (pts[i] - c).squaredNorm();
      if (d2 < best_d2 || (d2 == best_d2 && i < best)) {
        best_d2 = d2;
        best = i;
      }
    };
    if (global) {
      for (std::size_t i = 0; i < pts.size(); ++i) {
        if (pts[i].allFinite()) consider(i);
      }
    } else {
      for (std::size_t i : members) consider(i);
    }
    ref.nearest_per_voxel.push_back(best);
    if (global && taken[best] != 0) continue;
    taken[best] = 1;
    ref.indices.push_back(best);
  }
  return ref;
}

}  // namespace

class FusionVoxelNearestModes : public ::testing::TestWithParam<const char*> {};

TEST_P(FusionVoxelNearestModes, EqualsBruteForce) {
  for (unsigned seed : {1u, 2u, 3u}) {
    for (double leaf : {0.01, 0.025, 0.07}) {
      const auto pts = sheet_points(seed, 3000);
      cf::VoxelNearestParams p;
      p.leaf_size_m = leaf;
      p.search = GetParam();
      const auto got = cf::voxel_nearest_downsample(pts, p);
      const auto ref = brute_force(pts, leaf, p.search == "global");
      ASSERT_EQ(got.indices, ref.indices) << "seed " << seed << " leaf " << leaf;
      EXPECT_EQ(got.nearest_per_voxel, ref.nearest_per_voxel);
      ASSERT_EQ(got.centroids.size(), ref.centroids.size());
      for (std::size_t k = 0; k < ref.centroids.size(); ++k) EXPECT_EQ(got.centroids[k], ref.centroids[k]);
      for (std::size_t k = 0; k < got.indices.size(); ++k) EXPECT_EQ(got.points[k], pts[got.indices[k]]);
      EXPECT_EQ(got.num_voxels, ref.centroids.size());
      EXPECT_EQ(got.num_repeated, ref.centroids.size() - ref.indices.size());
    }
  }
}

TEST_P(FusionVoxelNearestModes, EmptyAndNonFiniteInput) {
  cf::VoxelNearestParams p;
  p.search = GetParam();
  const auto empty = cf::voxel_nearest_downsample({}, p);
  EXPECT_TRUE(empty.points.empty());
  EXPECT_EQ(empty.num_voxels, 0u);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Vector3d> pts{{nan, 0, 0}, {0.5, 0.5, 0.5}, {inf, 1, 1}, {0.501, 0.5, 0.5}};
  const auto r = cf::voxel_nearest_downsample(pts, p);
  EXPECT_EQ(r.num_non_finite, 2u);
  ASSERT_EQ(r.indices.size(), 1u);  // both finite points in one 1 cm voxel
  EXPECT_EQ(r.indices[0], 1u);      // equal distance to the centroid: the smaller index
}

INSTANTIATE_TEST_SUITE_P(Search, FusionVoxelNearestModes, ::testing::Values("within_voxel", "global"));

TEST(FusionVoxelNearest, WithinVoxelKeepsOnePointPerVoxel) {
  const auto pts = sheet_points(7, 5000);
  cf::VoxelNearestParams p;
  p.leaf_size_m = 0.02;
  const auto r = cf::voxel_nearest_downsample(pts, p);
  EXPECT_EQ(r.points.size(), r.num_voxels);
  for (std::size_t k = 0; k < r.points.size(); ++k) {
    EXPECT_EQ(key_of(r.points[k], p.leaf_size_m), key_of(r.centroids[k], p.leaf_size_m));
  }
}

TEST(FusionVoxelNearest, MinPointsPerVoxelDropsSparseVoxels) {
  const auto pts = sheet_points(4, 2000);
  cf::VoxelNearestParams p;
  p.leaf_size_m = 0.03;
  p.min_points_per_voxel = 5;
  const auto r = cf::voxel_nearest_downsample(pts, p);
  std::map<Key, int> count;
  for (const auto& q : pts) ++count[key_of(q, p.leaf_size_m)];
  std::size_t dense = 0;
  for (const auto& [k, n] : count) dense += n >= 5 ? 1 : 0;
  EXPECT_EQ(r.points.size(), dense);
  EXPECT_EQ(r.num_voxels, count.size());
}

TEST(FusionVoxelNearest, InvalidParametersThrow) {
  cf::VoxelNearestParams p;
  p.leaf_size_m = 0.0;
  EXPECT_THROW(cf::voxel_nearest_downsample({{0, 0, 0}}, p), std::invalid_argument);
  p.leaf_size_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(cf::voxel_nearest_downsample({{0, 0, 0}}, p), std::invalid_argument);
  p = {};
  p.search = "kdtree";
  EXPECT_THROW(cf::voxel_nearest_downsample({{0, 0, 0}}, p), std::invalid_argument);
  p = {};
  p.leaf_size_m = 1e-3;  // 2^20 voxels of 1 mm: about 1 km
  EXPECT_THROW(cf::voxel_nearest_downsample({{5000.0, 0, 0}}, p), std::out_of_range);
}

// PCL's VoxelGrid (centroids, computed in float) over the same voxels: the same voxel count and,
// voxel by voxel, centroids within float rounding (points ~1 m: 1e-6 m).
TEST(FusionVoxelNearest, SameVoxelsAndCentroidsAsPclVoxelGrid) {
  const auto pts_d = sheet_points(11, 20000);
  // Round to float first so both see the same coordinates.
  std::vector<Vector3d> pts;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& q : pts_d) {
    const Eigen::Vector3f f = q.cast<float>();
    pts.push_back(f.cast<double>());
    cloud->push_back(pcl::PointXYZ(f.x(), f.y(), f.z()));
  }
  const float leaf = 0.02f;
  cf::VoxelNearestParams p;
  p.leaf_size_m = static_cast<double>(leaf);
  const auto ours = cf::voxel_nearest_downsample(pts, p);

  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  grid.setLeafSize(leaf, leaf, leaf);
  pcl::PointCloud<pcl::PointXYZ> out;
  grid.filter(out);
  ASSERT_EQ(out.size(), ours.centroids.size());
  std::map<Key, Vector3d> by_voxel;
  for (const auto& c : ours.centroids) by_voxel[key_of(c, p.leaf_size_m)] = c;
  std::size_t matched = 0;
  for (const auto& q : out) {
    const Vector3d c(q.x, q.y, q.z);
    const auto it = by_voxel.find(key_of(c, p.leaf_size_m));
    ASSERT_NE(it, by_voxel.end()) << "PCL centroid " << c.transpose() << " has no voxel of ours";
    EXPECT_LT((it->second - c).norm(), 1e-6);
    ++matched;
  }
  EXPECT_EQ(matched, ours.centroids.size());
}
