// FILL-DBSCAN (paper 2.4, DESIGN §5 step 12): one stalk per plant from the stalk points of a frame,
// although leaves split a stalk into several segments. Steps (docs/algorithms/stalks.md):
//   1. drop non-finite points (counted);
//   2. segments: per stalk mask, 3D DBSCAN (segment_eps_m, segment_min_points) of its points; each
//      cluster is a segment, the 3D noise is dropped (counted). With segment_clustering off, each
//      mask is one segment as it is;
//   3. project every segment point onto the ground plane, the plane through the origin perpendicular
//      to `up` (the paper's X-Z plane; `up` = minus gravity from the IMU, so a tilted robot projects
//      onto the true ground plane): 2D coordinates (p.e1, p.e2), height h = p.up (GroundBasis);
//   4. 2D DBSCAN of all projected points (plane_eps_m, plane_min_points);
//   5. merge: each segment joins the 2D cluster holding most of its points (ties: the lower
//      cluster); the segments of one 2D cluster form one stalk. A segment with no point in any 2D
//      cluster is dropped (counted). With plane_eps_m >= segment_eps_m and plane_min_points <=
//      segment_min_points that cannot happen: projection never lengthens a distance, so every 3D
//      core point is a 2D core point, and a whole 3D cluster lies in one 2D cluster.
// A stalk's centre: the centroid of its points, i.e. the 2D centroid (c1, c2) of their projections
// on the ground plane placed at their mean height: centre = c1 e1 + c2 e2 + mean(h) up. (At the mean
// height, not the median or the lowest: only there does the 2D centroid of a tilted stalk lie on its
// axis; seen from one side it lies 2 r / pi off the axis towards the viewer.) Its diameter: the points cut into slabs
// diameter_slab_m high along up; in each slab with >= diameter_min_slab_points points, the extent of
// the projections along their principal axis (a stalk seen from one side still spans 2 r across);
// diameter = the median over those slabs (NaN if none qualifies). Depth noise inflates it by about
// the noise; a tilt adds slab height x tan(tilt).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cornfusion/stalks/dbscan.hpp"

namespace cornfusion::stalks {

struct FillDbscanParams {
  /// 2D DBSCAN on the ground plane. Paper 2.4: 0.01 m and 20 (depth-camera density). Sparser points
  /// (LiDAR, phone or terrestrial scans): raise eps to the k-distance of the data (suggest_eps_m()),
  /// keeping it well below half the plant spacing (~0.2 m), or lower min_points.
  double plane_eps_m = 0.01;
  int plane_min_points = 20;
  /// 3D DBSCAN of each mask's points into segments (same defaults and guidance).
  double segment_eps_m = 0.01;
  int segment_min_points = 20;
  /// Off: each mask is one segment as it is (no 3D clustering, no 3D noise dropped).
  bool segment_clustering = true;
  /// Slab height along up for the diameter estimate [m].
  double diameter_slab_m = 0.02;
  /// Slabs with fewer points do not count for the diameter.
  int diameter_min_slab_points = 5;

  DbscanParams plane() const { return {plane_eps_m, plane_min_points}; }
  DbscanParams segment() const { return {segment_eps_m, segment_min_points}; }

  template <typename B>
  static void describe(B& p) {
    using P = FillDbscanParams;
    p.field("plane_eps_m", &P::plane_eps_m, "ground-plane DBSCAN radius [m] (paper 0.01; sparse data: larger)")
        .greater_than(0.0);
    p.field("plane_min_points", &P::plane_min_points, "ground-plane DBSCAN core size, itself included (paper 20)")
        .min(1);
    p.field("segment_eps_m", &P::segment_eps_m, "3D DBSCAN radius for a mask's segments [m]").greater_than(0.0);
    p.field("segment_min_points", &P::segment_min_points, "3D DBSCAN core size, itself included").min(1);
    p.field("segment_clustering", &P::segment_clustering, "cluster each mask in 3D (off: a mask is one segment)");
    p.field("diameter_slab_m", &P::diameter_slab_m, "slab height for the diameter estimate [m]").greater_than(0.0);
    p.field("diameter_min_slab_points", &P::diameter_min_slab_points, "points a slab needs to count for the diameter")
        .min(2);
  }
};

/// @throws StalksError(kInvalidParameter) naming the field, for what describe() rejects (and NaN).
void validate(const FillDbscanParams& params);

/// The ground plane's frame: e1, e2, up orthonormal, right-handed (e1 x e2 = up). e1 is the
/// component of the points' frame's x axis perpendicular to up (y if up is within 45 deg of x),
/// so for up = z: e1 = x, e2 = y.
struct GroundBasis {
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX();
  Eigen::Vector3d e2 = Eigen::Vector3d::UnitY();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
};

/// @param up the anti-gravity direction in the points' frame, any length > 0.
/// @throws StalksError(kBadUpVector) if up is zero or not finite.
GroundBasis ground_basis(const Eigen::Vector3d& up);

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Stalk {
  std::vector<std::size_t> point_indices;  ///< into the input points, ascending
  std::vector<std::uint32_t> mask_ids;     ///< the masks its segments came from, ascending, distinct
  std::size_t num_segments = 0;
  Eigen::Vector3d centre_m = Eigen::Vector3d::Constant(kNaN);  ///< the file comment's definition
  Eigen::Vector2d centre_plane_m = Eigen::Vector2d::Constant(kNaN);  ///< (c1, c2) in GroundBasis
  double diameter_m = kNaN;
  double height_min_m = kNaN, height_max_m = kNaN;  ///< of its points along up
  std::size_t num_points() const noexcept { return point_indices.size(); }
};

struct FillDbscanResult {
  static constexpr int kNone = -1;
  std::vector<Stalk> stalks;       ///< in the order of the 2D clusters (dbscan.hpp numbering)
  std::vector<int> stalk_of_point; ///< per input point: index into stalks, or kNone
  GroundBasis basis;
  std::size_t num_non_finite = 0;        ///< input points skipped
  std::size_t num_segment_noise = 0;     ///< finite points that were 3D noise in their mask
  std::size_t num_segments = 0;          ///< 3D segments found (all masks)
  std::size_t num_segments_dropped = 0;  ///< segments in no 2D cluster
  std::size_t num_plane_noise = 0;       ///< projected points that were 2D noise
};

/// FILL-DBSCAN over one frame's stalk points (any frame, metres).
/// @param mask_ids per point, the stalk mask (segmentation instance) it came from; empty: one mask.
/// @param up anti-gravity in the points' frame (see ground_basis()).
/// Empty input (or only non-finite points): no stalks.
/// @throws StalksError: kInvalidParameter as validate(); kSizeMismatch if mask_ids is neither
///         empty nor one per point; kBadUpVector as ground_basis().
FillDbscanResult fill_dbscan(const std::vector<Eigen::Vector3d>& points_m, const std::vector<std::uint32_t>& mask_ids,
                             const Eigen::Vector3d& up, const FillDbscanParams& params);

/// The baseline FILL-DBSCAN is measured against (paper 2.4 / 3.3, Fig. 5): plain DBSCAN in 3D of all the
/// frame's stalk points together (segment_eps_m, segment_min_points; masks ignored), each 3D cluster one
/// stalk. A stalk split by an occluding leaf stays in pieces. Same result layout as fill_dbscan(): stalks
/// in cluster order, each with the masks of its points, its centre, extent and diameter as defined above;
/// num_segment_noise = the 3D noise, num_segments = the clusters, each Stalk::num_segments = 1; no 2D step.
/// @throws StalksError as fill_dbscan().
FillDbscanResult dbscan_3d_stalks(const std::vector<Eigen::Vector3d>& points_m,
                                  const std::vector<std::uint32_t>& mask_ids, const Eigen::Vector3d& up,
                                  const FillDbscanParams& params);

/// A DBSCAN radius for data of unknown density, the k-distance rule: the `quantile` of the points'
/// k-distances (k_distances_m(), k = min_points), so that that fraction of the points is core.
/// Non-finite points are ignored. No finite point: NaN.
/// @throws StalksError(kInvalidParameter) if min_points < 1 or quantile is not in [0, 1].
double suggest_eps_m(const std::vector<Eigen::Vector3d>& points_m, int min_points, double quantile);

}  // namespace cornfusion::stalks
