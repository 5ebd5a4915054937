// DBSCAN (Ester, Kriegel, Sander, Xu, KDD 1996) on a kd-tree, in 2D and 3D: the clustering of paper
// 2.4 (FILL-DBSCAN, fill_dbscan.hpp, uses it twice). Definitions, exactly as scikit-learn's
// sklearn.cluster.DBSCAN computes them (test_dbscan_sklearn checks it):
//   N(p)   = { q : |p - q|^2 <= eps^2 }, the closed eps-ball, p itself included, duplicates counted;
//            |p - q|^2 summed over the coordinates in order, in double (the same arithmetic as
//            scikit-learn's kd-tree, so ties at exactly eps agree)
//   core   : |N(p)| >= min_points                  (sklearn: min_samples, "includes the point itself")
//   border : not core, and some core point in N(p)
//   noise  : the rest (label kNoise)
// Clusters: the connected components of the core points under "q in N(p)", each with the border
// points of its cores. Numbering and ties: clusters are numbered 0, 1, ... in the order of their
// smallest core-point index; a border point within eps of cores of several clusters goes to the
// lowest-numbered one (sklearn's sequential expansion gives the same: it grows each cluster
// completely, seeded from the cores in index order). So the labels equal sklearn's labels_ exactly,
// not only up to renumbering. Any permutation of the input gives the same partition of the core
// points and the same noise set; only the border ties and the numbering follow the index order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::stalks {

struct DbscanParams {
  /// Neighbourhood radius [m] (closed ball). Paper 2.4: 0.01 m for depth-camera stalk points.
  double eps_m = 0.01;
  /// Minimum |N(p)| of a core point, the point itself included. Paper 2.4: 20.
  int min_points = 20;

  template <typename B>
  static void describe(B& p) {
    using P = DbscanParams;
    p.field("eps_m", &P::eps_m, "DBSCAN neighbourhood radius, closed ball [m]").greater_than(0.0);
    p.field("min_points", &P::min_points, "points within eps_m (itself included) that make a core point").min(1);
  }
};

/// @throws StalksError(kInvalidParameter) naming the field: eps_m not a finite number > 0 (or so
///         small that eps_m^2 underflows to 0), min_points < 1.
void validate(const DbscanParams& params);

enum class PointKind : std::uint8_t { kNoise = 0, kBorder = 1, kCore = 2 };

struct DbscanResult {
  static constexpr int kNoise = -1;
  std::vector<int> labels;        ///< per input point: cluster 0 .. num_clusters - 1, or kNoise
  std::vector<PointKind> kinds;   ///< per input point
  int num_clusters = 0;
  std::size_t num_core = 0, num_border = 0, num_noise = 0;
};

/// Clusters `points_m`. Empty input gives an empty result (no clusters).
/// @throws StalksError(kInvalidParameter) as validate(); StalksError(kNonFinitePoint) naming the
///         first point with a NaN / Inf coordinate (filter them first: fill_dbscan() does).
DbscanResult dbscan(const std::vector<Eigen::Vector3d>& points_m, const DbscanParams& params);
DbscanResult dbscan(const std::vector<Eigen::Vector2d>& points_m, const DbscanParams& params);

/// The k-distance of every point: the distance to its k-th nearest point, itself counted first (so
/// k = min_points gives the smallest eps that makes the point a core point). Input order.
/// Fewer than k points: the distance to the farthest one. Empty input: empty result.
/// @throws StalksError(kInvalidParameter) if k < 1; StalksError(kNonFinitePoint) as dbscan().
std::vector<double> k_distances_m(const std::vector<Eigen::Vector3d>& points_m, int k);
std::vector<double> k_distances_m(const std::vector<Eigen::Vector2d>& points_m, int k);

}  // namespace cornfusion::stalks
