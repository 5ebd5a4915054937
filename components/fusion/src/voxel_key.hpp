// Voxel indices shared by the downsampling and the NDT grid. Internal to cornfusion_fusion.
// Voxel (i, j, k) of edge `leaf` holds the points with floor(x / leaf) = i (likewise y, z): the same
// voxel boundaries as PCL's VoxelGrid (multiples of the leaf size from the origin).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace cornfusion::fusion::detail {

/// Each index must satisfy |i| < 2^20 so that three of them pack into 63 bits.
inline constexpr int64_t kMaxVoxelIndex = (int64_t{1} << 20) - 1;

using VoxelIndex = std::array<int64_t, 3>;

/// @pre p finite, leaf_m > 0. @throws std::out_of_range if an index exceeds kMaxVoxelIndex.
inline VoxelIndex voxel_index(const Eigen::Vector3d& p, double leaf_m) {
  VoxelIndex v{};
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor(p[a] / leaf_m);
    if (!(std::abs(f) <= static_cast<double>(kMaxVoxelIndex))) {
      throw std::out_of_range("voxel index out of range: coordinate " + std::to_string(p[a]) + " m with voxel size " +
                              std::to_string(leaf_m) + " m (at most 2^20 voxels from the origin per axis)");
    }
    v[static_cast<std::size_t>(a)] = static_cast<int64_t>(f);
  }
  return v;
}

/// Packs an index (each component within +-kMaxVoxelIndex) into a key whose order is lexicographic
/// in (i, j, k).
inline uint64_t pack(const VoxelIndex& v) {
  constexpr int64_t kOffset = int64_t{1} << 20;
  return (static_cast<uint64_t>(v[0] + kOffset) << 42) | (static_cast<uint64_t>(v[1] + kOffset) << 21) |
         static_cast<uint64_t>(v[2] + kOffset);
}

}  // namespace cornfusion::fusion::detail
