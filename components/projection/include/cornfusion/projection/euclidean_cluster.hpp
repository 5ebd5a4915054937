// Euclidean clustering (paper 2.3, eq. 3) on our kd-tree, as PCL's EuclideanClusterExtraction defines it:
// two points are connected when d(p_i, p_j) = |p_i - p_j| < tolerance; a cluster is a connected component
// (grown by radius searches from a seed, breadth first); components smaller than min_points or larger than
// max_points are discarded.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::projection {

struct ClusterOptions {
  double tolerance_m = 0.05;      ///< connection distance (strictly less) [m], > 0
  std::size_t min_points = 1;     ///< smaller clusters are discarded
  std::size_t max_points = std::numeric_limits<std::size_t>::max();  ///< larger clusters are discarded
};

/// The clusters of `points` as index lists, each sorted ascending; clusters sorted by size (largest first),
/// equal sizes by their smallest index. Non-finite points belong to no cluster. Empty input: no cluster.
/// @throws std::invalid_argument for tolerance not > 0 or non-finite, or min_points > max_points.
std::vector<std::vector<uint32_t>> euclidean_clusters(const std::vector<Eigen::Vector3f>& points,
                                                      const ClusterOptions& options);

/// Which cluster is an object's own ("main") one.
enum class MainClusterRule {
  kLargest,  ///< the most points; ties -> the nearer (smaller mean z, the camera's depth), then smaller index
  kNearest,  ///< the smallest mean z; ties -> the larger, then smaller index
};

/// "largest" / "nearest" -> the rule. @throws std::invalid_argument for another name.
MainClusterRule main_cluster_rule(const std::string& name);

/// The index (into `clusters`) of the main cluster by `rule`, or -1 if `clusters` is empty.
int main_cluster(const std::vector<Eigen::Vector3f>& points, const std::vector<std::vector<uint32_t>>& clusters,
                 MainClusterRule rule);

}  // namespace cornfusion::projection
