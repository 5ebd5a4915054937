// Leaf merging with equidistant expansion polygons (paper 2.2, Figs. 3-4; DESIGN §5 step 5).
//
// Every leaf instance (a fragment) is expanded by r (region.hpp: the paper's circles or the exact
// offset). Two fragments whose expanded regions overlap (intersection area > min_overlap_px2) are
// linked unless one of our refusals applies (docs/algorithms/leaf_postprocess.md, "Clustering"):
//   keep_touching_apart    their own pixels touch (8-neighbours) or overlap: a boundary the segmenter drew;
// and with a depth frame:
//   require_contact_depth  a side has fewer than 5 valid depth pixels within r_i + r_j of the other (no evidence);
//   max_depth_step_m       the median depths z_i, z_j of those pixels differ by more (a leaf in front of another);
//   max_gap_depth_step_m   the gap the closing would fill (pixels of closing(P_i ∪ P_j, max r) in neither, within
//                          r_i of P_i and r_j of P_j) lies farther than max(z_i, z_j) + the step, or (with
//                          gap_holes_behind) has no valid depth, in more than max_gap_behind_fraction of its
//                          pixels (>= 5 of them): background between two leaves, not the leaf seen edge-on nor
//                          an occluder in front of it.
// Every overlapping pair is decided on its own and listed in LeafMergeResult::candidates. The
// connected components (union-find) are the merged leaves. The outline of a merged leaf:
//   closing   fragments ∪ shrink(⋃ expand(fragment_i, r_c), r_c): gaps narrower than 2 r_c are filled,
//             the outline is not inflated (default; r_c = the largest radius of the cluster)
//   inflated  ⋃ expand(fragment_i, r_i): the expanded outline of paper Fig. 4 (then single leaves are
//             replaced by their expansion too)
// Radius: radius_px, or with radius_m > 0 the metric radius r_i = fx radius_m / z_i, z_i the median
// depth of fragment i's pixels (clamped to [min_radius_px, max_radius_px]; radius_px where it has no
// valid depth). Stalks and unknown-class instances pass through unchanged, as do single leaves with
// the closing outline.
//
// A merged leaf: id = the smallest id of the instances merged; fragment_ids = the sorted ids of the merged
// instances (their own fragment_ids where they have some); class leaf; score = the fragments' maximum;
// contours = the outline's outer rings (holes filled), largest first; box = their pixel bounds; mask =
// labels: pixel value k (1..254) where input fragment fragment_ids[k-1] covers it (254 also for any
// later index), 255 where only the outline does (filled gaps / inflation). OverlapCheck reads them.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "cornfusion/common/instances.hpp"
#include "cornfusion/leaf_postprocess/depth.hpp"
#include "cornfusion/leaf_postprocess/region.hpp"

namespace cornfusion::leaf_postprocess {

using common::InstanceSet;

/// Mask value of outline pixels that no fragment covers.
inline constexpr uint8_t kGapLabel = 255;
/// Largest fragment label in a merged leaf's mask.
inline constexpr uint8_t kMaxFragmentLabel = 254;

struct LeafMergeParams {
  std::string method = "exact_offset";  ///< "circles" (paper) | "exact_offset" (Minkowski sum)
  std::string outline = "closing";      ///< "closing" | "inflated" (paper Fig. 4)
  double radius_px = 4.0;               ///< expansion distance [px]
  double radius_m = 0.0;                ///< > 0: metric expansion distance [m] (needs depth)
  double min_radius_px = 1.0;           ///< metric radius clamp [px]
  double max_radius_px = 60.0;
  double min_depth_m = 0.1;             ///< depth pixels outside [min, max] are not valid
  double max_depth_m = 10.0;
  double point_spacing_px = 2.0;        ///< circles: largest spacing of the circle centres [px]
  double arc_tolerance_px = 0.1;        ///< largest sagitta of a polygonised arc [px]
  int max_circles_per_fragment = 20000; ///< circles: cap per contour (spacing widened, counted)
  double min_overlap_px2 = 0.0;         ///< expanded regions overlap if their intersection is larger [px^2]
  double max_depth_step_m = 0.05;       ///< > 0: no link across a larger depth step at the contact (0 = the paper)
  bool keep_touching_apart = true;      ///< no link between fragments whose pixels touch (false = the paper)
  double max_gap_depth_step_m = 0.05;   ///< > 0: no link where the gap to be bridged lies farther behind [m]
  double max_gap_behind_fraction = 0.3; ///< ... in more than this fraction of its pixels
  bool gap_holes_behind = true;         ///< gap pixels without a valid depth count as behind
  bool require_contact_depth = true;    ///< no link unless both sides have depth at the contact
  int queue_size = 30;                  ///< component: messages per input awaiting partners (stamp pairing)

  template <typename B>
  static void describe(B& p) {
    using P = LeafMergeParams;
    p.field("method", &P::method, "expansion: the paper's equidistant circles, or the exact offset (Clipper)")
        .choices({"circles", "exact_offset"});
    p.field("outline", &P::outline, "merged outline: closing (gaps filled, not inflated) or inflated (paper Fig. 4)")
        .choices({"closing", "inflated"});
    p.field("radius_px", &P::radius_px, "expansion distance [px] (fallback without depth when radius_m > 0)")
        .range(0.0, 1000.0);
    p.field("radius_m", &P::radius_m, "metric expansion distance [m]: px = fx d / z per fragment; 0 = use radius_px")
        .range(0.0, 1.0);
    p.field("min_radius_px", &P::min_radius_px, "smallest metric radius [px]").range(0.0, 1000.0);
    p.field("max_radius_px", &P::max_radius_px, "largest metric radius [px]").range(0.0, 1000.0);
    p.check("max_radius_px", [](const P& v) -> std::string {
      return v.max_radius_px >= v.min_radius_px ? "" : "must be >= min_radius_px";
    });
    p.field("min_depth_m", &P::min_depth_m, "nearest valid depth [m]").range(0.0, 100.0);
    p.field("max_depth_m", &P::max_depth_m, "farthest valid depth [m]").range(0.0, 100.0);
    p.check("max_depth_m", [](const P& v) -> std::string {
      return v.max_depth_m > v.min_depth_m ? "" : "must be > min_depth_m";
    });
    p.field("point_spacing_px", &P::point_spacing_px, "circles: largest spacing of the points along an edge [px]")
        .range(0.01, 1000.0);
    p.field("arc_tolerance_px", &P::arc_tolerance_px, "largest distance of a polygonised arc from the circle [px]")
        .range(0.001, 10.0);
    p.field("max_circles_per_fragment", &P::max_circles_per_fragment,
            "circles: at most this many per contour (the spacing is widened beyond)")
        .range(1, 10000000);
    p.field("min_overlap_px2", &P::min_overlap_px2, "expanded contours overlap if they share more than this [px^2]")
        .range(0.0, 1e9);
    p.field("max_depth_step_m", &P::max_depth_step_m,
            "no link where the two fragments' depths near their contact differ by more [m] (needs depth; 0 = off, the paper)")
        .range(0.0, 10.0);
    p.field("keep_touching_apart", &P::keep_touching_apart,
            "no link between fragments whose own pixels touch or overlap (a boundary the segmenter drew); false = the paper");
    p.field("max_gap_depth_step_m", &P::max_gap_depth_step_m,
            "no link where the gap the closing would fill lies farther than this behind both fragments' contact depths [m] "
            "(background between two leaves; needs depth; 0 = off)")
        .range(0.0, 10.0);
    p.field("max_gap_behind_fraction", &P::max_gap_behind_fraction,
            "... in more than this fraction of the gap's valid depth pixels (of all its pixels with gap_holes_behind)")
        .range(0.0, 1.0);
    p.field("gap_holes_behind", &P::gap_holes_behind,
            "the gap rule counts gap pixels without a valid depth as behind (and divides by all gap pixels)");
    p.field("require_contact_depth", &P::require_contact_depth,
            "no link unless both fragments have >= 5 valid depth pixels near their contact (needs depth; false = linked without evidence)");
    p.field("queue_size", &P::queue_size,
            "depth-paired mode (metric radius or a depth rule on): messages per input kept while waiting for the other inputs of the same stamp")
        .range(1, 1000);
  }
};

/// @throws std::invalid_argument naming the field.
void validate(const LeafMergeParams& params);

/// One pair of leaf fragments whose expanded contours overlap, and what decided it.
struct LinkCandidate {
  enum class Decision { kLinked, kTouching, kNoContactDepth, kDepthStep, kGapBehind };
  std::size_t i = 0, j = 0;            ///< input indices, i < j
  Decision decision = Decision::kLinked;
  double contact_depth_i_m = -1.0;     ///< median depth of i's pixels near j (-1: not measured / < 5 samples)
  double contact_depth_j_m = -1.0;
  std::size_t gap_px = 0;              ///< gap pixels (measured with depth only)
  std::size_t gap_valid_px = 0;        ///< ... with a valid depth
  std::size_t gap_behind_px = 0;       ///< ... farther than max_gap_depth_step_m behind both contact depths
  double gap_median_depth_m = -1.0;    ///< median valid gap depth (-1: none)
};

struct LeafMergeResult {
  InstanceSet instances;  ///< input order; a merged leaf at the place of its first fragment
  std::size_t leaf_fragments = 0;              ///< leaf instances in
  std::size_t merged_leaves = 0;               ///< output leaves made of >= 2 fragments
  std::size_t fragments_without_depth = 0;     ///< metric radius: fell back to radius_px
  std::size_t spacing_widened = 0;             ///< circles: contours whose spacing max_circles widened
  std::size_t links_refused_by_depth = 0;      ///< overlapping pairs not linked: a depth step at their contact
  std::size_t links_refused_touching = 0;      ///< overlapping pairs not linked: their own pixels touch
  std::size_t links_refused_gap_behind = 0;    ///< overlapping pairs not linked: the gap lies behind them
  std::size_t links_refused_no_depth = 0;      ///< overlapping pairs not linked: no depth at their contact
  std::vector<LinkCandidate> candidates;       ///< every pair of leaf fragments whose expansions overlap
  std::vector<double> radius_px;               ///< per input instance (0 for non-leaves)
};

/// Merges the leaf fragments of `in` (file comment). `depth` is needed (non-null) only if
/// params.radius_m > 0. Empty `in.instances`: empty output.
/// @throws std::invalid_argument as validate(params), or when radius_m > 0 and depth is null;
///         PostprocessError as validate(depth, ...) and kBadBox / kBadMask / kBadContour for an instance.
LeafMergeResult merge_leaves(const InstanceSet& in, const LeafMergeParams& params, const DepthFrame* depth = nullptr);

/// The ExpansionOptions of `params` with radius `radius_px`.
ExpansionOptions expansion_options(const LeafMergeParams& params, double radius_px);

}  // namespace cornfusion::leaf_postprocess
