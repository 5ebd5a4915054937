// Depth downsampling (DESIGN §5 step 8, paper 2.3): a voxel grid, each occupied voxel's centroid
// replaced by the nearest original point, so the output keeps measured points (fine detail) rather
// than synthetic centroids. Frame-agnostic (any frame, metres).
//
// Voxels: voxel (i, j, k) holds the points with floor(x / leaf) = i, likewise y and z (the voxel
// boundaries of PCL's VoxelGrid). Centroid = mean of the voxel's points in input order.
// Nearest point, exact, two modes (VoxelNearestParams::search):
//   "within_voxel" (default): the nearest point among the voxel's own points: a linear scan of the
//     voxel after grouping the points by a sort (O(n log n) in all); every voxel yields exactly one
//     distinct point lying in it, so the output has one point per voxel, like the voxel grid it replaces.
//   "global": the nearest point of the whole cloud to the centroid (what a kd-tree query over the
//     cloud returns, the paper's wording). Exact through the voxel hash: voxel shells around the
//     centroid's voxel are searched until no unvisited voxel can hold a nearer point. Two voxels can
//     then pick the same point; it is reported once (the first voxel in output order keeps it).
// Ties (equal squared distance): the smaller input index. Non-finite points are skipped and counted.
// Output order: voxels in lexicographic (i, j, k) order.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::fusion {

struct VoxelNearestParams {
  double leaf_size_m = 0.01;             ///< voxel edge [m]
  std::string search = "within_voxel";   ///< "within_voxel" | "global" (see the file comment)
  int min_points_per_voxel = 1;          ///< voxels with fewer points yield nothing

  template <typename B>
  static void describe(B& p) {
    using P = VoxelNearestParams;
    p.field("leaf_size_m", &P::leaf_size_m, "voxel edge of the depth downsampling [m]").greater_than(0.0).max(10.0);
    p.field("search", &P::search, "nearest original point within the voxel, or in the whole cloud")
        .choices({"within_voxel", "global"});
    p.field("min_points_per_voxel", &P::min_points_per_voxel, "voxels with fewer points are dropped").range(1, 1000000);
  }
};

/// @throws std::invalid_argument naming the field when a declaration of describe() is violated.
void validate(const VoxelNearestParams& params);

struct VoxelNearestResult {
  std::vector<Eigen::Vector3d> points;   ///< the chosen original points, one per kept voxel (global: distinct)
  std::vector<std::size_t> indices;      ///< their indices into the input
  std::vector<Eigen::Vector3d> centroids;  ///< per kept voxel (>= min_points_per_voxel), voxel order
  std::vector<std::size_t> nearest_per_voxel;  ///< per kept voxel: its nearest point's index (global: may repeat)
  std::size_t num_voxels = 0;            ///< occupied voxels (before min_points_per_voxel)
  std::size_t num_non_finite = 0;        ///< skipped input points
  std::size_t num_repeated = 0;          ///< "global": voxels whose nearest point another voxel already chose
};

/// Downsamples `points_m`. Empty input (or only non-finite points): empty result.
/// @throws std::invalid_argument as validate().
/// @throws std::out_of_range if a point lies more than 2^20 voxels from the origin on an axis.
VoxelNearestResult voxel_nearest_downsample(const std::vector<Eigen::Vector3d>& points_m,
                                            const VoxelNearestParams& params);

}  // namespace cornfusion::fusion
