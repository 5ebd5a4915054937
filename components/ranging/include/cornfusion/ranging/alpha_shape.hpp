// The 2D alpha shape of a point set: the union of the Delaunay triangles whose circumradius is at
// most the alpha radius (the "regularised" alpha shape; PCL's ConcaveHull alpha and MATLAB's
// alphaShape radius mean the same radius). Isolated points and dangling edges of the alpha complex
// have no area and are not part of it. alpha = +infinity keeps every triangle: the convex hull.
//
// Boundary as polygons, OGC-style: one polygon per edge-connected set of kept triangles; its outer
// ring counter-clockwise, its holes clockwise; rings are simple (a ring never repeats a vertex), a
// hole may touch its outer ring and two polygons may touch at single vertices. Collinear points on a
// boundary edge chain are ring vertices (nothing is simplified).
// Input handling (non-finite skipped, duplicates merged, < 3 or collinear points): delaunay.hpp.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "cornfusion/ranging/delaunay.hpp"

namespace cornfusion::ranging {

struct AlphaShapeOptions {
  /// Keep a Delaunay triangle iff its circumradius <= this [m]. Larger: smoother, fills notches and
  /// holes; smaller than half the point spacing: nothing left. +infinity: the convex hull.
  double alpha_radius_m = std::numeric_limits<double>::infinity();
};

/// Rings of canonical input indices (delaunay.hpp), not closed (the first vertex is not repeated),
/// each starting at its smallest index.
struct IndexPolygon {
  std::vector<std::size_t> outer;               ///< counter-clockwise
  std::vector<std::vector<std::size_t>> holes;  ///< clockwise, ordered by their first index
  double area_m2 = 0.0;                         ///< outer minus holes (sum of its triangles)
};

struct AlphaShape {
  std::vector<IndexPolygon> polygons;  ///< largest area first (ties: smaller first index)
  std::vector<std::array<std::size_t, 3>> triangles;  ///< the kept Delaunay triangles, counter-clockwise
  double area_m2 = 0.0;                ///< sum of the kept triangles' areas
  std::size_t num_delaunay_triangles = 0;  ///< before the circumradius filter
  std::vector<std::size_t> canonical_index;  ///< as DelaunayTriangulation
  std::size_t num_unique_points = 0;
  std::size_t num_duplicate_points = 0;
  std::size_t num_non_finite_points = 0;
  bool collinear = false;
};

/// Alpha shape of `points_m`. Empty input, < 3 unique points or collinear input: no polygon, area 0.
/// @throws std::invalid_argument if options.alpha_radius_m is not > 0 (NaN included).
/// @throws std::length_error as delaunay_2d().
AlphaShape alpha_shape_2d(const std::vector<Eigen::Vector2d>& points_m, const AlphaShapeOptions& options);

/// Circumradius [m] of the triangle a, b, c as alpha_shape_2d() computes it:
/// |ab| |bc| |ca| / (2 |(b - a) x (c - a)|); +infinity for a degenerate triangle.
double circumradius_m(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c);

/// The distinct vertices of every ring of `shape`, sorted ascending.
std::vector<std::size_t> boundary_vertices(const AlphaShape& shape);

}  // namespace cornfusion::ranging
