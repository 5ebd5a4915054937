#include "cornfusion/fusion/voxel_nearest.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <utility>

#include "cornfusion/common/param_validator.hpp"
#include "voxel_key.hpp"

namespace cornfusion::fusion {

void validate(const VoxelNearestParams& params) { common::validate_params(params, "VoxelNearestParams"); }

namespace {

struct Group {
  uint64_t key = 0;
  detail::VoxelIndex index{};
  std::size_t begin = 0, end = 0;  ///< range in the sorted order
};

/// Nearest point of [begin, end) of `order` to c; updates best (squared distance, input index).
void scan(const std::vector<Eigen::Vector3d>& points, const std::vector<std::size_t>& order, std::size_t begin,
          std::size_t end, const Eigen::Vector3d& c, double& best_d2, std::size_t& best) {
  for (std::size_t k = begin; k < end; ++k) {
    const std::size_t i = order[k];
    const double d2 = (points[i] - c).squaredNorm();
    if (d2 < best_d2 || (d2 == best_d2 && i < best)) {
      best_d2 = d2;
      best = i;
    }
  }
}

}  // namespace

VoxelNearestResult voxel_nearest_downsample(const std::vector<Eigen::Vector3d>& points_m,
                                            const VoxelNearestParams& params) {
  validate(params);
  const bool global = params.search == "global";
  const double leaf = params.leaf_size_m;
  VoxelNearestResult out;

  std::vector<std::pair<uint64_t, std::size_t>> keyed;
  keyed.reserve(points_m.size());
  for (std::size_t i = 0; i < points_m.size(); ++i) {
    if (!points_m[i].allFinite()) {
      ++out.num_non_finite;
      continue;
    }
    keyed.emplace_back(detail::pack(detail::voxel_index(points_m[i], leaf)), i);
  }
  // (key, index) pairs are unique: sorting them orders by voxel, then by input index.
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::size_t> order(keyed.size());
  std::vector<Group> groups;
  for (std::size_t k = 0; k < keyed.size(); ++k) {
    order[k] = keyed[k].second;
    if (k == 0 || keyed[k].first != keyed[k - 1].first) {
      Group g;
      g.key = keyed[k].first;
      g.index = detail::voxel_index(points_m[keyed[k].second], leaf);
      g.begin = k;
      groups.push_back(g);
    }
    groups.back().end = k + 1;
  }
  out.num_voxels = groups.size();

  std::unordered_map<uint64_t, std::size_t> by_key;
  if (global) {
    by_key.reserve(groups.size() * 2);
    for (std::size_t g = 0; g < groups.size(); ++g) by_key.emplace(groups[g].key, g);
  }
  std::vector<char> taken(global ? points_m.size() : 0, 0);

  for (const Group& g : groups) {
    if (g.end - g.begin < static_cast<std::size_t>(params.min_points_per_voxel)) continue;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t k = g.begin; k < g.end; ++k) sum += points_m[order[k]];
    const Eigen::Vector3d c = sum / static_cast<double>(g.end - g.begin);
    out.centroids.push_back(c);

    double best_d2 = std::numeric_limits<double>::infinity();
    std::size_t best = std::numeric_limits<std::size_t>::max();
    scan(points_m, order, g.begin, g.end, c, best_d2, best);
    if (global) {
      // Shell r: the voxels at Chebyshev index distance r from the centroid's voxel (the centroid
      // lies in that voxel's closed box). Every point of shell r or beyond is at least
      // margin + (r - 1) * leaf from the centroid (margin: the centroid's distance to its voxel's
      // nearest face), so the search stops at the first shell whose bound exceeds the best distance
      // (an equal bound is still searched: a tie with a smaller index may sit there).
      double margin = std::numeric_limits<double>::infinity();  // distance to the nearest face of its voxel
      for (int a = 0; a < 3; ++a) {
        const double lo = static_cast<double>(g.index[static_cast<std::size_t>(a)]) * leaf;
        margin = std::min({margin, c[a] - lo, lo + leaf - c[a]});
      }
      margin = std::max(margin, 0.0);
      for (int64_t r = 1;; ++r) {
        const double reach = margin + static_cast<double>(r - 1) * leaf;  // lower bound for shell r
        if (reach * reach > best_d2) break;
        for (int64_t dx = -r; dx <= r; ++dx) {
          for (int64_t dy = -r; dy <= r; ++dy) {
            for (int64_t dz = -r; dz <= r; ++dz) {
              if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;
              const detail::VoxelIndex n{g.index[0] + dx, g.index[1] + dy, g.index[2] + dz};
              if (std::abs(n[0]) > detail::kMaxVoxelIndex || std::abs(n[1]) > detail::kMaxVoxelIndex ||
                  std::abs(n[2]) > detail::kMaxVoxelIndex) {
                continue;  // no point can lie there (voxel_index() range)
              }
              const auto it = by_key.find(detail::pack(n));
              if (it == by_key.end()) continue;
              const Group& h = groups[it->second];
              scan(points_m, order, h.begin, h.end, c, best_d2, best);
            }
          }
        }
      }
      out.nearest_per_voxel.push_back(best);
      if (taken[best] != 0) {
        ++out.num_repeated;
        continue;
      }
      taken[best] = 1;
    }
    if (!global) out.nearest_per_voxel.push_back(best);
    out.indices.push_back(best);
    out.points.push_back(points_m[best]);
  }
  return out;
}

}  // namespace cornfusion::fusion
