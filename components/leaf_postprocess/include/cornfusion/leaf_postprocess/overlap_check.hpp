// Overlap check (end of paper 3.1, DESIGN §5 step 6): does a merged leaf hold one surface or two?
//
// For every leaf with >= 2 fragment_ids and a LeafMerge label mask (leaf_merge.hpp): the depth pixels
// inside its outline (every stride_px-th row and column, depth in [min_depth_m, max_depth_m]) are
// back-projected and clustered (euclidean_cluster.hpp, cluster_tolerance_m). A cluster is a surface if
// it holds at least max(min_surface_points, min_surface_fraction x all fragment points) points of the
// fragments (gap pixels connect clusters but do not count). Each fragment goes to the surface holding
// most of its points (ties: the larger surface); a fragment on no surface goes with the primary.
// One surface with fragments: the leaf is kept whole. Several: the leaf is split into one leaf per
// surface, or (on_overlap = keep_primary, the paper's literal rule) only the primary one is kept.
//
// Primary surface: the one with the most fragment points (the leaf the segmentation saw most of);
// ties: the nearer (smaller mean depth), then the one with the smallest fragment id.
//
// A leaf made from a group: its fragments' pixels plus the gap pixels whose depth point lies on its
// surface (dilated to the sampling stride, within the gap); contours = outer contours of that, largest
// first; mask relabelled as LeafMerge does; id = the input's id for the primary (if among its
// fragment_ids), else the group's smallest fragment id.
#pragma once

#include <cstddef>
#include <string>

#include "cornfusion/common/instances.hpp"
#include "cornfusion/leaf_postprocess/depth.hpp"

namespace cornfusion::leaf_postprocess {

using common::InstanceSet;

struct OverlapCheckParams {
  double cluster_tolerance_m = 0.02;   ///< Euclidean clustering distance [m]
  int min_surface_points = 30;         ///< a surface holds at least this many fragment points
  double min_surface_fraction = 0.15;  ///< ... and this fraction of the leaf's fragment points
  int stride_px = 2;                   ///< depth sampling: every stride-th row and column [px]
  double min_depth_m = 0.1;            ///< valid depth window [m]
  double max_depth_m = 10.0;
  std::string on_overlap = "split";    ///< "split": one leaf per surface; "keep_primary": drop the others
  int queue_size = 30;                 ///< component: messages per input awaiting partners (stamp pairing)

  template <typename B>
  static void describe(B& p) {
    using P = OverlapCheckParams;
    p.field("cluster_tolerance_m", &P::cluster_tolerance_m, "Euclidean clustering distance [m]").range(0.0005, 1.0);
    p.field("min_surface_points", &P::min_surface_points, "a surface holds at least this many fragment depth points")
        .range(1, 10000000);
    p.field("min_surface_fraction", &P::min_surface_fraction,
            "... and at least this fraction of the leaf's fragment depth points").range(0.0, 1.0);
    p.field("stride_px", &P::stride_px, "sample every stride-th depth row and column [px]").range(1, 64);
    p.field("min_depth_m", &P::min_depth_m, "nearest valid depth [m]").range(0.0, 100.0);
    p.field("max_depth_m", &P::max_depth_m, "farthest valid depth [m]").range(0.0, 100.0);
    p.check("max_depth_m", [](const P& v) -> std::string {
      return v.max_depth_m > v.min_depth_m ? "" : "must be > min_depth_m";
    });
    p.field("on_overlap", &P::on_overlap, "two surfaces: split into one leaf each, or keep the primary only (paper)")
        .choices({"split", "keep_primary"});
    p.field("queue_size", &P::queue_size, "messages per input kept while waiting for the other inputs of the same stamp")
        .range(1, 1000);
  }
};

/// @throws std::invalid_argument naming the field.
void validate(const OverlapCheckParams& params);

struct OverlapCheckResult {
  InstanceSet instances;           ///< input order; the leaves of a split at the input's place, primary first
  std::size_t checked = 0;         ///< leaves with >= 2 fragments and a label mask
  std::size_t split = 0;           ///< of those, found to hold several surfaces
  std::size_t dropped_leaves = 0;  ///< keep_primary: non-primary leaves removed
  std::size_t without_depth = 0;   ///< checked leaves with no surface at all (kept whole)
};

/// Checks every merged leaf of `in` against `depth` (file comment). Other instances pass unchanged.
/// Empty `in.instances`: empty output.
/// @throws std::invalid_argument as validate(params); PostprocessError as validate(depth, ...),
///         kBadBox / kBadMask for an instance.
OverlapCheckResult check_overlap(const InstanceSet& in, const DepthFrame& depth, const OverlapCheckParams& params);

}  // namespace cornfusion::leaf_postprocess
