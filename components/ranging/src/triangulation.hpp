// Private: the full triangulation with ghost triangles (one per convex-hull edge, with the vertex
// at infinity), so that the star of every vertex is a closed cycle. delaunay.cpp builds it,
// alpha_shape.cpp walks it.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::ranging::detail {

inline constexpr int kInfinite = -1;  ///< the vertex at infinity of the ghost triangles

/// Vertices counter-clockwise; n[i] is the triangle across the edge opposite v[i]. A ghost triangle
/// (a, b, kInfinite) stands for the hull edge a->b seen from outside: the outside is left of a->b.
/// The vertex at infinity is always v[2].
struct Triangle {
  std::array<int, 3> v{};
  std::array<int, 3> n{};
  bool ghost() const { return v[2] == kInfinite; }
  int index_of(int vertex) const { return v[0] == vertex ? 0 : (v[1] == vertex ? 1 : 2); }
};

struct Triangulation {
  std::vector<Triangle> triangles;  ///< real and ghost; empty when there is no real triangle
  std::vector<std::size_t> canonical_index;
  std::size_t num_unique_points = 0;
  std::size_t num_duplicate_points = 0;
  std::size_t num_non_finite_points = 0;
  bool collinear = false;
};

/// Vertex ids are indices into `points_m`.
Triangulation triangulate(const std::vector<Eigen::Vector2d>& points_m);

}  // namespace cornfusion::ranging::detail
