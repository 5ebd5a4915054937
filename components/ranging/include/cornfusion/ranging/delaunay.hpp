// Delaunay triangulation of a point set in the plane (exact predicates, predicates.hpp).
//
// Input handling, shared by everything built on it (alpha_shape.hpp, object_range.hpp):
//   non-finite points (NaN / inf in either coordinate) are skipped and counted;
//   duplicates (bitwise-equal coordinates after -0 == +0) are merged into the first occurrence,
//   the one with the smallest input index, and counted; every index in a result is such a
//   canonical index into the caller's vector;
//   fewer than 3 unique points, or all unique points on one line: no triangle (not an error).
// Cocircular points (grids) have several Delaunay triangulations; one of them is returned,
// deterministically for a given input.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::ranging {

/// "No point": a skipped (non-finite) input, or a missing extreme.
inline constexpr std::size_t kNoIndex = std::numeric_limits<std::size_t>::max();

struct DelaunayTriangulation {
  /// Counter-clockwise vertex triples (indices into the input), no zero-area triangle.
  std::vector<std::array<std::size_t, 3>> triangles;
  /// Per input point: the index of its canonical copy (itself unless a duplicate), kNoIndex if skipped.
  std::vector<std::size_t> canonical_index;
  std::size_t num_unique_points = 0;      ///< finite and distinct
  std::size_t num_duplicate_points = 0;   ///< finite copies merged into an earlier point
  std::size_t num_non_finite_points = 0;  ///< skipped
  bool collinear = false;                 ///< >= 3 unique points, all on one line (exactly)
};

/// Triangulates `points_m`. Empty input returns an empty triangulation.
/// @throws std::length_error for more than 2^30 points.
DelaunayTriangulation delaunay_2d(const std::vector<Eigen::Vector2d>& points_m);

}  // namespace cornfusion::ranging
