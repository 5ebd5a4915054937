#include "cornfusion/leaf_postprocess/region_cells.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace cornfusion::leaf_postprocess {
namespace {

// Edges mark the cells this close to them too: a point on a cell side marks both cells, and the rings as
// intersect() sees them (on Clipper's 1/1024 px grid, so up to 0.0007 px off the float vertices) stay covered.
constexpr double kMarginPx = 2.0 / 1024.0;

int cell_of(double v, double s) { return static_cast<int>(std::floor(v / s)); }

}  // namespace

CellCover cell_cover(const Region& region, double cell_px) {
  if (!std::isfinite(cell_px) || !(cell_px > 0.0)) {
    throw std::invalid_argument("cell_cover: cell_px must be finite and > 0, got " + std::to_string(cell_px));
  }
  CellCover c;
  c.cell_px = cell_px;
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const Contour& ring : region.rings) {
    for (std::size_t k = 0, n = ring.size(); k < n; ++k) {
      const cv::Point2f& p = ring[k];
      const cv::Point2d d = cv::Point2d(ring[(k + 1) % n]) - cv::Point2d(p);
      c.perimeter_px += std::hypot(d.x, d.y);
      c.max_abs_px = std::max({c.max_abs_px, std::fabs(static_cast<double>(p.x)), std::fabs(static_cast<double>(p.y))});
      x0 = std::min(x0, static_cast<double>(p.x));
      y0 = std::min(y0, static_cast<double>(p.y));
      x1 = std::max(x1, static_cast<double>(p.x));
      y1 = std::max(y1, static_cast<double>(p.y));
    }
  }
  if (!(x0 <= x1 && y0 <= y1)) return c;
  const double s = cell_px;
  const double col0 = std::floor((x0 - kMarginPx) / s), row0 = std::floor((y0 - kMarginPx) / s);
  const double cols = std::floor((x1 + kMarginPx) / s) - col0 + 1.0;
  const double rows = std::floor((y1 + kMarginPx) / s) - row0 + 1.0;
  if (cols * rows > static_cast<double>(kMaxCoverCells) || std::fabs(col0) > 1e9 || std::fabs(row0) > 1e9) {
    c.too_large = true;
    return c;
  }
  c.col0 = static_cast<int>(col0);
  c.row0 = static_cast<int>(row0);
  c.cols = static_cast<int>(cols);
  c.rows = static_cast<int>(rows);
  c.cells.assign(static_cast<std::size_t>(c.cols) * static_cast<std::size_t>(c.rows), CellCover::kOutside);
  auto at = [&](int col, int row) -> uint8_t& {
    return c.cells[static_cast<std::size_t>(row - c.row0) * static_cast<std::size_t>(c.cols) +
                   static_cast<std::size_t>(col - c.col0)];
  };
  // Boundary: every edge in pieces no longer than a cell, each marking the cells of its (widened) box.
  for (const Contour& ring : region.rings) {
    for (std::size_t k = 0, n = ring.size(); k < n; ++k) {
      const double ax = ring[k].x, ay = ring[k].y, bx = ring[(k + 1) % n].x, by = ring[(k + 1) % n].y;
      const auto pieces = std::max(1.0, std::ceil(std::hypot(bx - ax, by - ay) / s));
      for (double t = 0; t < pieces; ++t) {
        const double t0 = t / pieces, t1 = (t + 1.0) / pieces;
        const double px = ax + t0 * (bx - ax), py = ay + t0 * (by - ay);
        const double qx = ax + t1 * (bx - ax), qy = ay + t1 * (by - ay);
        const int i0 = std::max(c.col0, cell_of(std::min(px, qx) - kMarginPx, s));
        const int i1 = std::min(c.col0 + c.cols - 1, cell_of(std::max(px, qx) + kMarginPx, s));
        const int j0 = std::max(c.row0, cell_of(std::min(py, qy) - kMarginPx, s));
        const int j1 = std::min(c.row0 + c.rows - 1, cell_of(std::max(py, qy) + kMarginPx, s));
        for (int j = j0; j <= j1; ++j) {
          for (int i = i0; i <= i1; ++i) at(i, j) = CellCover::kBoundary;
        }
      }
    }
  }
  // Inside: the winding number of each remaining cell's centre, from the edges crossing its row's centre line.
  std::vector<std::pair<double, int>> crossings;  // x, winding step
  for (int j = c.row0; j < c.row0 + c.rows; ++j) {
    const double yc = (j + 0.5) * s;
    crossings.clear();
    for (const Contour& ring : region.rings) {
      for (std::size_t k = 0, n = ring.size(); k < n; ++k) {
        const double ax = ring[k].x, ay = ring[k].y, bx = ring[(k + 1) % n].x, by = ring[(k + 1) % n].y;
        if ((ay <= yc) == (by <= yc)) continue;
        crossings.emplace_back(ax + (yc - ay) / (by - ay) * (bx - ax), ay <= yc ? 1 : -1);
      }
    }
    std::sort(crossings.begin(), crossings.end());
    int winding = 0;
    std::size_t next = 0;
    for (int i = c.col0; i < c.col0 + c.cols; ++i) {
      const double xc = (i + 0.5) * s;
      while (next < crossings.size() && crossings[next].first < xc) winding += crossings[next++].second;
      if (winding != 0 && at(i, j) == CellCover::kOutside) at(i, j) = CellCover::kInside;
    }
  }
  return c;
}

CoverOverlap compare_covers(const CellCover& a, const CellCover& b) {
  if (a.cell_px != b.cell_px) throw std::invalid_argument("compare_covers: covers of different cell sizes");
  if (a.too_large || b.too_large) return CoverOverlap::kUndecided;
  const int i0 = std::max(a.col0, b.col0), i1 = std::min(a.col0 + a.cols, b.col0 + b.cols);
  const int j0 = std::max(a.row0, b.row0), j1 = std::min(a.row0 + a.rows, b.row0 + b.rows);
  bool both = false;
  for (int j = j0; j < j1; ++j) {
    const uint8_t* ra = a.cells.data() + static_cast<std::size_t>(j - a.row0) * static_cast<std::size_t>(a.cols);
    const uint8_t* rb = b.cells.data() + static_cast<std::size_t>(j - b.row0) * static_cast<std::size_t>(b.cols);
    for (int i = i0; i < i1; ++i) {
      const uint8_t ca = ra[i - a.col0], cb = rb[i - b.col0];
      if (ca == CellCover::kInside && cb == CellCover::kInside) return CoverOverlap::kSharesInsideCell;
      both = both || (ca != CellCover::kOutside && cb != CellCover::kOutside);
    }
  }
  return both ? CoverOverlap::kUndecided : CoverOverlap::kDisjoint;
}

std::optional<bool> overlap_exceeds(const CellCover& a, const CellCover& b, double min_area_px2) {
  constexpr double kGridErrorPx2PerPx = 0.001;  // >= the grid's half step times sqrt(2): 0.00069 px
  constexpr double kExactFloatPx = 16384.0;     // 2^24 grid steps: a float holds every grid coordinate below it
  switch (compare_covers(a, b)) {
    case CoverOverlap::kDisjoint:
      return 0.0 > min_area_px2;
    case CoverOverlap::kSharesInsideCell:
      if (a.max_abs_px < kExactFloatPx && b.max_abs_px < kExactFloatPx &&
          min_area_px2 < a.cell_px * a.cell_px - kGridErrorPx2PerPx * (a.perimeter_px + b.perimeter_px)) {
        return true;
      }
      return std::nullopt;
    case CoverOverlap::kUndecided:
      break;
  }
  return std::nullopt;
}

}  // namespace cornfusion::leaf_postprocess
