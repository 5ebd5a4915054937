#include "cornfusion/leaf_postprocess/euclidean_cluster.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace cornfusion::leaf_postprocess {
namespace {

std::size_t find(std::vector<std::size_t>& parent, std::size_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

/// 21 bits per axis (cells of >= 1 mm over +-1 km are unique; beyond, cells alias, which only costs time).
uint64_t cell_key(int64_t x, int64_t y, int64_t z) {
  constexpr uint64_t kMask = (uint64_t{1} << 21) - 1;
  return (static_cast<uint64_t>(x) & kMask) | ((static_cast<uint64_t>(y) & kMask) << 21) |
         ((static_cast<uint64_t>(z) & kMask) << 42);
}

}  // namespace

EuclideanClusters euclidean_clusters(const std::vector<Eigen::Vector3f>& points, double tolerance_m) {
  if (!std::isfinite(tolerance_m) || !(tolerance_m > 0.0)) {
    throw std::invalid_argument("euclidean_clusters: tolerance_m must be finite and > 0, got " +
                                std::to_string(tolerance_m));
  }
  const std::size_t n = points.size();
  EuclideanClusters out;
  out.label.assign(n, -1);
  std::vector<std::array<int64_t, 3>> cell(n);
  std::unordered_map<uint64_t, std::vector<std::size_t>> grid;
  grid.reserve(n);
  const double inv = 1.0 / tolerance_m;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = points[i];
    if (!p.allFinite()) continue;
    for (int a = 0; a < 3; ++a) cell[i][static_cast<std::size_t>(a)] = static_cast<int64_t>(std::floor(static_cast<double>(p[a]) * inv));
    grid[cell_key(cell[i][0], cell[i][1], cell[i][2])].push_back(i);
  }
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  const float tol2 = static_cast<float>(tolerance_m * tolerance_m);
  for (std::size_t i = 0; i < n; ++i) {
    if (!points[i].allFinite()) continue;
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        for (int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find(cell_key(cell[i][0] + dx, cell[i][1] + dy, cell[i][2] + dz));
          if (it == grid.end()) continue;
          for (const std::size_t j : it->second) {
            if (j <= i) continue;
            if ((points[i] - points[j]).squaredNorm() > tol2) continue;
            const std::size_t a = find(parent, i), b = find(parent, j);
            if (a != b) parent[std::max(a, b)] = std::min(a, b);
          }
        }
      }
    }
  }
  // Roots -> clusters by size (desc), then by the root (= smallest index) ascending.
  std::unordered_map<std::size_t, std::size_t> count;
  for (std::size_t i = 0; i < n; ++i) {
    if (points[i].allFinite()) ++count[find(parent, i)];
  }
  std::vector<std::pair<std::size_t, std::size_t>> roots(count.begin(), count.end());  // (root, size)
  std::sort(roots.begin(), roots.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  std::unordered_map<std::size_t, int> index;
  for (std::size_t k = 0; k < roots.size(); ++k) {
    index[roots[k].first] = static_cast<int>(k);
    out.size.push_back(roots[k].second);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (points[i].allFinite()) out.label[i] = index[find(parent, i)];
  }
  return out;
}

}  // namespace cornfusion::leaf_postprocess
