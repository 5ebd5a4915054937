// Our Euclidean clustering (kd-tree + radius growth, components/projection/euclidean_cluster.hpp) gives the
// same clusters as PCL's pcl::EuclideanClusterExtraction (FLANN kd-tree) on the same inputs: random clouds
// of several densities, Gaussian blobs, and structured clouds (lines and planes whose spacing is just below
// or just above the tolerance). Both use d < tolerance (FLANN's radius search is strict).
#include <algorithm>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include "cornfusion/projection/euclidean_cluster.hpp"

namespace {

namespace cp = cornfusion::projection;
using Clusters = std::set<std::vector<uint32_t>>;

Clusters ours(const std::vector<Eigen::Vector3f>& pts, double tol, std::size_t min_points) {
  cp::ClusterOptions o;
  o.tolerance_m = tol;
  o.min_points = min_points;
  const auto c = cp::euclidean_clusters(pts, o);
  return Clusters(c.begin(), c.end());
}

Clusters pcl_clusters(const std::vector<Eigen::Vector3f>& pts, double tol, std::size_t min_points) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : pts) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  tree->setInputCloud(cloud);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(tol);
  ec.setMinClusterSize(static_cast<int>(min_points));
  ec.setMaxClusterSize(std::numeric_limits<int>::max());
  ec.setSearchMethod(tree);
  ec.setInputCloud(cloud);
  std::vector<pcl::PointIndices> found;
  ec.extract(found);
  Clusters out;
  for (const auto& c : found) {
    std::vector<uint32_t> v(c.indices.begin(), c.indices.end());
    std::sort(v.begin(), v.end());
    out.insert(v);
  }
  return out;
}

void expect_same(const std::vector<Eigen::Vector3f>& pts, double tol, std::size_t min_points = 1) {
  const Clusters a = ours(pts, tol, min_points), b = pcl_clusters(pts, tol, min_points);
  EXPECT_EQ(a.size(), b.size()) << pts.size() << " points, tolerance " << tol;
  EXPECT_TRUE(a == b) << "cluster sets differ";
}

std::vector<Eigen::Vector3f> uniform(int n, float extent, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, extent);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  return pts;
}

TEST(EuclideanClustersVsPcl, RandomCloudsOfSeveralDensities) {
  // 2000 points in a 1 m cube: mean spacing ~8 cm; tolerances from sparse (many singletons) to one cluster.
  for (unsigned seed : {1u, 2u, 3u}) {
    const auto pts = uniform(2000, 1.0f, seed);
    for (double tol : {0.03, 0.06, 0.08, 0.1, 0.2}) expect_same(pts, tol);
  }
}

TEST(EuclideanClustersVsPcl, GaussianBlobsWithMinimumSize) {
  std::mt19937 rng(9);
  std::normal_distribution<float> g(0.0f, 0.03f);
  std::vector<Eigen::Vector3f> pts;
  const Eigen::Vector3f centres[] = {{0, 0, 1}, {0.3f, 0, 1.2f}, {0.1f, 0.25f, 2}, {0.5f, 0.5f, 0.5f}};
  int k = 0;
  for (const auto& c : centres) {
    for (int i = 0; i < 300 + 200 * k; ++i) pts.push_back(c + Eigen::Vector3f(g(rng), g(rng), g(rng)));
    ++k;
  }
  for (double tol : {0.01, 0.02, 0.05}) {
    expect_same(pts, tol, 1);
    expect_same(pts, tol, 20);
  }
}

TEST(EuclideanClustersVsPcl, StructuredLinesAndPlanes) {
  // Lines of points 1 cm apart, lines 3 cm apart; planes of a 1 cm grid 4 cm apart in z; tolerances just
  // below / above each spacing (never equal to one: ties are decided by float rounding).
  std::vector<Eigen::Vector3f> lines;
  for (int l = 0; l < 10; ++l) {
    for (int i = 0; i < 100; ++i) lines.emplace_back(0.01f * static_cast<float>(i), 0.03f * static_cast<float>(l), 1.0f);
  }
  for (double tol : {0.009, 0.011, 0.029, 0.031}) expect_same(lines, tol);
  std::vector<Eigen::Vector3f> planes;
  for (int z = 0; z < 3; ++z) {
    for (int i = 0; i < 30; ++i) {
      for (int j = 0; j < 30; ++j) {
        planes.emplace_back(0.01f * static_cast<float>(i), 0.01f * static_cast<float>(j), 1.0f + 0.04f * static_cast<float>(z));
      }
    }
  }
  for (double tol : {0.009, 0.015, 0.039, 0.041}) expect_same(planes, tol);
}

TEST(EuclideanClustersVsPcl, ADepthLikeSurfaceWithBackground) {
  // A curved leaf-like sheet at ~1 m with 3 mm spacing and noise, plus sparse background 0.5 m behind.
  std::mt19937 rng(4);
  std::normal_distribution<float> noise(0.0f, 0.002f);
  std::uniform_real_distribution<float> u(-0.2f, 0.2f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 40; ++j) {
      const float x = -0.09f + 0.003f * static_cast<float>(i), y = -0.06f + 0.003f * static_cast<float>(j);
      pts.emplace_back(x, y, 1.0f + 2.0f * x * x + noise(rng));
    }
  }
  for (int i = 0; i < 300; ++i) pts.emplace_back(u(rng), u(rng), 1.5f + 0.1f * u(rng));
  for (double tol : {0.005, 0.01, 0.02}) expect_same(pts, tol);
}

}  // namespace
