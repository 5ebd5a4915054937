// DBSCAN on the kd-tree of kdtree.hpp; the definitions and the tie rule: dbscan.hpp.
// Two passes: (1) core flags by counting each point's eps-neighbours (stopping at min_points);
// (2) clusters grown from the unlabelled cores in index order, depth-first, querying only cores.
// A cluster is complete before the next one starts, so a border point goes to the first cluster
// (in index order of its seed) that reaches it, as in scikit-learn.
#include "cornfusion/stalks/dbscan.hpp"

#include <cmath>
#include <string>

#include "cornfusion/stalks/error.hpp"
#include "kdtree.hpp"

namespace cornfusion::stalks {

namespace {

template <int D>
using Vec = Eigen::Matrix<double, D, 1>;

template <int D>
std::vector<std::array<double, D>> to_arrays(const std::vector<Vec<D>>& points) {
  std::vector<std::array<double, D>> out(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (int d = 0; d < D; ++d) {
      const double v = points[i][d];
      if (!std::isfinite(v)) {
        throw StalksError(StalksErrorCode::kNonFinitePoint,
                          "dbscan: point " + std::to_string(i) + " has a non-finite coordinate");
      }
      out[i][static_cast<std::size_t>(d)] = v;
    }
  }
  return out;
}

template <int D>
DbscanResult run_dbscan(const std::vector<Vec<D>>& points, const DbscanParams& params) {
  validate(params);
  detail::KdTree<D> tree(to_arrays<D>(points));
  const std::size_t n = points.size();
  const double r2 = params.eps_m * params.eps_m;
  const auto min_points = static_cast<std::size_t>(params.min_points);

  DbscanResult result;
  result.labels.assign(n, DbscanResult::kNoise);
  result.kinds.assign(n, PointKind::kNoise);
  for (std::size_t i = 0; i < n; ++i) {
    if (tree.count_radius(tree.point(i), r2, min_points) >= min_points) {
      result.kinds[i] = PointKind::kCore;
      ++result.num_core;
    }
  }

  std::vector<std::size_t> stack;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (result.kinds[seed] != PointKind::kCore || result.labels[seed] != DbscanResult::kNoise) continue;
    const int label = result.num_clusters++;
    result.labels[seed] = label;
    tree.mark(seed);
    stack.assign(1, seed);
    while (!stack.empty()) {
      const std::size_t c = stack.back();
      stack.pop_back();
      // Only the unlabelled neighbours matter: the labelled ones are marked out of the tree.
      tree.radius_unmarked(tree.point(c), r2, [&](std::size_t q) {
        result.labels[q] = label;
        tree.mark(q);
        if (result.kinds[q] == PointKind::kCore) {
          stack.push_back(q);
        } else {
          result.kinds[q] = PointKind::kBorder;
          ++result.num_border;
        }
      });
    }
  }
  result.num_noise = n - result.num_core - result.num_border;
  return result;
}

template <int D>
std::vector<double> run_k_distances(const std::vector<Vec<D>>& points, int k) {
  if (k < 1) {
    throw StalksError(StalksErrorCode::kInvalidParameter, "k_distances_m: k must be >= 1, got " + std::to_string(k));
  }
  const detail::KdTree<D> tree(to_arrays<D>(points));
  std::vector<double> out(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::vector<double> d2 = tree.k_nearest_squared(tree.point(i), static_cast<std::size_t>(k));
    out[i] = std::sqrt(d2.back());
  }
  return out;
}

}  // namespace

void validate(const DbscanParams& params) {
  if (!(std::isfinite(params.eps_m) && params.eps_m > 0.0) || !(params.eps_m * params.eps_m > 0.0)) {
    throw StalksError(StalksErrorCode::kInvalidParameter,
                      "DbscanParams.eps_m: must be a finite number > 0 (with eps_m^2 > 0), got " +
                          std::to_string(params.eps_m));
  }
  if (params.min_points < 1) {
    throw StalksError(StalksErrorCode::kInvalidParameter,
                      "DbscanParams.min_points: must be >= 1, got " + std::to_string(params.min_points));
  }
}

DbscanResult dbscan(const std::vector<Eigen::Vector3d>& points_m, const DbscanParams& params) {
  return run_dbscan<3>(points_m, params);
}

DbscanResult dbscan(const std::vector<Eigen::Vector2d>& points_m, const DbscanParams& params) {
  return run_dbscan<2>(points_m, params);
}

std::vector<double> k_distances_m(const std::vector<Eigen::Vector3d>& points_m, int k) {
  return run_k_distances<3>(points_m, k);
}

std::vector<double> k_distances_m(const std::vector<Eigen::Vector2d>& points_m, int k) {
  return run_k_distances<2>(points_m, k);
}

}  // namespace cornfusion::stalks
