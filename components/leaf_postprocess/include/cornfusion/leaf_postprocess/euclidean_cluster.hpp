// Euclidean clustering (as PCL's EuclideanClusterExtraction): two points belong to one cluster when a
// chain of points, each within the tolerance of the next, joins them. Own uniform-grid neighbour search
// (cell = tolerance, 27 cells per query) and union-find; no PCL.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::leaf_postprocess {

struct EuclideanClusters {
  std::vector<int> label;           ///< per point: its cluster, 0 = the largest
  std::vector<std::size_t> size;    ///< per cluster: points, descending (ties: smaller first point index first)
};

/// Clusters `points` [m] with `tolerance_m` (distance <= tolerance joins). Non-finite points get label -1
/// and belong to no cluster. Empty input: no clusters.
/// @throws std::invalid_argument unless tolerance_m is finite and > 0.
EuclideanClusters euclidean_clusters(const std::vector<Eigen::Vector3f>& points, double tolerance_m);

}  // namespace cornfusion::leaf_postprocess
