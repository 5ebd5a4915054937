// Coarse cell covers of regions: a cheap pre-test that settles most pairs before the exact (Clipper)
// intersection, and only where its answer is certain.
//
// The image plane is cut into square cells of `cell_px` (cell (i, j) = [i s, (i + 1) s] x [j s, (j + 1) s]).
// A region's cover marks every cell within 2/1024 px of one of its edges as boundary (twice the 1/1024 px
// grid intersect() rounds to), and every other cell whose centre is inside the region (non-zero rule) as
// inside; all the rest is outside. So the region lies in its boundary and inside cells, an inside cell lies
// wholly in the region, and two covers agree on where the cells are.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "cornfusion/leaf_postprocess/region.hpp"

namespace cornfusion::leaf_postprocess {

struct CellCover {
  enum Cell : uint8_t { kOutside = 0, kBoundary = 1, kInside = 2 };
  double cell_px = 4.0;
  int col0 = 0, row0 = 0;     ///< index of the first cell column / row
  int cols = 0, rows = 0;     ///< 0 x 0 for an empty region
  std::vector<uint8_t> cells; ///< rows x cols, row-major, Cell values
  bool too_large = false;     ///< over kMaxCoverCells cells: none built, compare_covers() answers kUndecided
  double perimeter_px = 0.0;  ///< the rings' total length
  double max_abs_px = 0.0;    ///< the largest |coordinate| of a vertex
};

/// The most cells a cover holds (a region beyond 4096 x 4096 px at 4 px cells is left to intersect()).
constexpr std::size_t kMaxCoverCells = std::size_t{1} << 20;

/// The cover of `region` with cells of `cell_px` (> 0, finite; @throws std::invalid_argument otherwise).
CellCover cell_cover(const Region& region, double cell_px);

enum class CoverOverlap {
  kDisjoint,         ///< no cell is boundary or inside in both: the regions are a positive distance apart
  kSharesInsideCell, ///< a cell is inside both: a ∩ b contains it, so its area is >= cell_px^2
  kUndecided,        ///< neither: ask intersect()
};

/// What the covers tell of a ∩ b (kUndecided when either is too_large). @throws std::invalid_argument for covers of different cell sizes.
CoverOverlap compare_covers(const CellCover& a, const CellCover& b);

/// Whether area_px2(intersect(a, b)) > min_area_px2, where the covers of a and b settle it: disjoint covers
/// give an empty intersection; a shared inside cell gives an area >= cell_px^2, which intersect() reproduces
/// within 0.001 px^2 per px of the two outlines (its 1/1024 px grid) while the vertices stay within
/// +-16384 px (floats hold its grid exactly). std::nullopt: only intersect() can tell.
std::optional<bool> overlap_exceeds(const CellCover& a, const CellCover& b, double min_area_px2);

}  // namespace cornfusion::leaf_postprocess
