// Planar regions in image pixels and the expansion of paper 2.2 (docs/algorithms/leaf_postprocess.md).
//
// A Region is a set of rings filled by the non-zero rule: a ring of positive signed (shoelace) area
// in the coordinates as given (x right, y down) is an outer boundary, one of negative area a hole.
// The boolean operations are exact on a 1/1024 px integer grid (Clipper); results are simple rings.
//
// Expansion of a contour C (a closed polyline, any number of vertices >= 1, self-touching allowed) by r:
//   exact offset  fill(C) ⊕ disc(r)  =  fill(C) ∪ (∂C ⊕ disc(r)), the Minkowski sum, round joins;
//                 arcs are chords whose sagitta is at most arc_tolerance_px (vertices on the true arc)
//   circles       fill(C) ∪ ⋃_k disc(p_k, r), p_k at equal spacing <= point_spacing_px along every
//                 edge (both ends included): the paper's construction (Fig. 3). Between two points
//                 its outline dips below the exact offset by r - sqrt(r^2 - s^2/4) ≈ s^2 / (8 r), so it
//                 converges to the exact offset as s -> 0 (quadratically).
// fill(C) of a ring with fewer than 3 vertices or zero area is empty, so a single point expands to a
// disc and a segment to a capsule (exact) or a chain of discs (circles).
#pragma once

#include <cstddef>
#include <vector>

#include "cornfusion/common/instances.hpp"

namespace cornfusion::leaf_postprocess {

using common::Contour;

struct Region {
  std::vector<Contour> rings;  ///< outer: signed area > 0, holes: < 0 (see the file comment)
  bool empty() const noexcept { return rings.empty(); }
};

enum class OffsetMethod {
  kCircles,      ///< the paper's equidistant circles
  kExactOffset,  ///< Minkowski sum with a disc (Clipper jtRound)
};

/// "circles", "exact_offset".
const char* to_string(OffsetMethod method) noexcept;

struct ExpansionOptions {
  OffsetMethod method = OffsetMethod::kExactOffset;
  double radius_px = 8.0;           ///< expansion distance r [px], >= 0 (0: the fill itself)
  double point_spacing_px = 2.0;    ///< circles: largest spacing of the points along an edge [px], > 0
  double arc_tolerance_px = 0.1;    ///< largest sagitta of a polygonised arc / circle [px], > 0
  /// circles: at most this many circles per contour; a longer contour gets a larger spacing
  /// (ExpansionStats::spacing_widened). Every vertex has a circle, so a contour with more vertices
  /// than this gets one circle per vertex.
  std::size_t max_circles = 20000;
};

/// @throws std::invalid_argument naming the field for a value outside its documented range.
void validate(const ExpansionOptions& options);

struct ExpansionStats {
  std::size_t circles = 0;          ///< circles drawn (circles method)
  bool spacing_widened = false;     ///< max_circles forced a larger spacing on some contour
};

/// The union of the filled contours (non-zero rule).
/// @throws PostprocessError kBadContour for a non-finite vertex or one beyond kMaxCoordinatePx.
Region region_of(const std::vector<Contour>& contours);

/// The expansion of the filled `contours` by options.radius_px (file comment). Empty input: empty.
/// @throws std::invalid_argument as validate(options); PostprocessError as region_of().
Region expand(const std::vector<Contour>& contours, const ExpansionOptions& options,
              ExpansionStats* stats = nullptr);

/// The erosion of `region` by a disc of `radius_px` (>= 0; arcs within arc_tolerance_px > 0).
/// @throws std::invalid_argument for a negative / non-finite radius or tolerance.
Region shrink(const Region& region, double radius_px, double arc_tolerance_px);

/// The union of `regions`.
Region unite(const std::vector<Region>& regions);

/// a ∩ b.
Region intersect(const Region& a, const Region& b);

/// Area [px^2] (outer minus holes); 0 for an empty region.
double area_px2(const Region& region);

/// Signed shoelace area of one ring [px^2].
double signed_area_px2(const Contour& ring);

/// The outer rings (holes dropped), largest first.
std::vector<Contour> outer_rings(const Region& region);

}  // namespace cornfusion::leaf_postprocess
