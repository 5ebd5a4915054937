// Triangle meshes from the field model: stalks as tapered tubes, leaves as single-sheet ribbons, the
// soil as its triangulated height field. Every triangle carries its instance id, class and plant id.
// Deterministic: the same field gives the same vertex arrays, bit for bit.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cornfusion/sim/field.hpp"

namespace cornfusion::sim {

/// An indexed triangle mesh in the world frame, with per-triangle labels.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices_world;
  /// Per-vertex unit normals for smooth shading (same size as vertices_world), or empty: flat shading.
  std::vector<Eigen::Vector3f> normals_world;
  std::vector<std::array<uint32_t, 3>> triangles;  ///< indices into vertices_world
  std::vector<uint32_t> instance_ids;  ///< per triangle
  std::vector<uint8_t> object_classes; ///< per triangle: kClassSoil / kClassLeaf / kClassStalk
  std::vector<uint32_t> plant_ids;     ///< per triangle, 0 = soil
  /// Seen only from outside: every triangle is wound outward ((v1 - v0) x (v2 - v0) points out) and no
  /// camera ray meets a back face before a front face (a closed tube; mesh_stalk()'s open bottom lies
  /// below the soil). Lets the camera's raster skip the back faces (TriangleRaster::set_object()).
  /// append() keeps it only where both meshes have it; transformed() keeps it (a rigid motion).
  bool outward_closed = false;

  std::size_t triangle_count() const { return triangles.size(); }
  bool empty() const { return triangles.empty(); }
  /// Appends `other` (indices re-based). @throws std::invalid_argument if exactly one of the two has normals.
  void append(const TriangleMesh& other);
  /// @throws std::invalid_argument if the per-triangle arrays, normals or indices are inconsistent.
  void check() const;
};

/// Tessellation. Defaults: stalk facets at most r·(1 − cos(π/12)) ≈ 3.4 % of r inside the true surface.
struct MeshParams {
  int stalk_sides = 12;        ///< n of the n-gon rings (≥ 3)
  bool stalk_top_cap = true;   ///< close the top with a fan (the bottom is below the soil)
  int leaf_half_samples = 2;   ///< cross-section segments per blade half (≥ 1): 2·n + 1 vertices across
  bool smooth_normals = true;  ///< fill TriangleMesh::normals_world
};

/// @throws std::invalid_argument naming the field (e.g. "MeshParams.stalk_sides must be >= 3, got 2").
void validate(const MeshParams& p);

/// Radial distance by which an n-gon ring inscribed in a circle of radius r falls inside the circle, at most.
double stalk_tessellation_error_m(double radius_m, int sides);

/// Tapered tube along the stalk axis: one n-gon ring per axis vertex, perpendicular to the local axis
/// direction, ring vertices on the circle of that vertex's radius (rotation-minimising frames, no twist).
/// Labels: stalk.instance_id, kClassStalk, plant_id; outward_closed with the top cap (sides and cap wound
/// outward). @throws std::invalid_argument on a malformed stalk (fewer than 2 vertices, radius count
/// mismatch, non-positive radius, repeated vertices).
TriangleMesh mesh_stalk(const Stalk& stalk, uint32_t plant_id, const MeshParams& params = {});

/// The blade swept along the midrib. At each midrib vertex, at arc length t ∈ [0, w] from the midrib
/// (w = half width), a half's cross-section point is
///   c + ±side · X(t) + normal · Z(t),  with direction angle α(τ) = fold + curl · τ / w,
///   X(t) = ∫₀ᵗ cos α,  Z(t) = ∫₀ᵗ sin α
/// (+side for one half, −side for the other: both halves rise towards the upper face). The blade is one
/// sheet; ray hits from either side report the normal facing the ray. A zero half width at the last vertex
/// becomes a single tip vertex. A sheath (Leaf::sheath_axis_world) is appended as an open tube of the same
/// labels. Labels: leaf.instance_id, kClassLeaf, plant_id.
/// @throws std::invalid_argument on a malformed leaf (array sizes differ, fewer than 2 vertices).
TriangleMesh mesh_leaf(const Leaf& leaf, uint32_t plant_id, const MeshParams& params = {});

/// `mesh` moved rigidly by T (vertices, normals; labels kept): a turntable's plant, a scenario's object.
TriangleMesh transformed(const TriangleMesh& mesh, const Eigen::Isometry3d& T);

/// The soil height field as two triangles per cell (diagonal as documented at Soil). Labels: soil.instance_id,
/// kClassSoil, plant id 0.
TriangleMesh mesh_soil(const Soil& soil, const MeshParams& params = {});

/// One mesh per object (soil first, then per plant its stalk and leaves, in instance-id order), so each can
/// be its own scene geometry and be replaced later (EmbreeScene::update_object). Objects that mesh to
/// nothing are left out.
std::vector<TriangleMesh> mesh_field(const Field& field, const MeshParams& params = {});

/// All meshes in one (order kept).
TriangleMesh merge(const std::vector<TriangleMesh>& meshes);

/// The triangles `triangles` of `mesh` (indices, in that order) with the vertices they use (in first-use
/// order), their normals and labels. @throws std::invalid_argument if an index is out of range.
TriangleMesh submesh(const TriangleMesh& mesh, const std::vector<uint32_t>& triangles);

/// A coarser mesh that stands in, in a camera's far views, for some triangles of a mesh (EmbreeScene: the
/// camera's level of detail).
struct StandIn {
  std::vector<uint32_t> replaces;  ///< the mesh's triangles it stands in for (indices); empty: all of them
  TriangleMesh mesh;               ///< with the labels of those triangles
};

/// A coarser leaf for far views (a camera's stand-in, EmbreeScene): the blade of mesh_leaf() through every
/// second centreline vertex (the first and the last kept) with half the cross-section segments per half (at
/// least 1), the sheath as mesh_leaf() makes it. Its vertices are vertices of mesh_leaf(leaf, ...); ~4x fewer
/// blade triangles at the defaults. Same labels. @throws std::invalid_argument as mesh_leaf().
TriangleMesh mesh_leaf_stand_in(const Leaf& leaf, uint32_t plant_id, const MeshParams& params = {});

/// A coarser stalk for far views: mesh_stalk() with half the sides (its vertices are mesh_stalk()'s: every
/// second one of each ring); empty (none) where params.stalk_sides is odd or < 6. Same labels.
/// @throws std::invalid_argument as mesh_stalk().
TriangleMesh mesh_stalk_stand_in(const Stalk& stalk, uint32_t plant_id, const MeshParams& params = {});

/// The soil in tiles of tile_cells x tile_cells cells (the grid's whole tiles; the cells of its last partial
/// row and column of tiles have none), each with a stand-in of cells twice as large inside and the tile's own
/// boundary vertices (the triangles of mesh_soil(soil, params) it replaces, the same vertices and normals), so
/// that a tile and its neighbours meet without cracks whichever of them is drawn coarse. ~2.7x fewer triangles
/// at 8 cells. @throws std::invalid_argument if tile_cells is odd or < 4, or as mesh_soil().
std::vector<StandIn> mesh_soil_stand_ins(const Soil& soil, const MeshParams& params = {}, int tile_cells = 8);

/// The stand-ins of every mesh_field() mesh, in its order: mesh_soil_stand_ins() for the soil,
/// mesh_stalk_stand_in() for a stalk, mesh_leaf_stand_in() for a leaf (each for the whole mesh).
std::vector<std::vector<StandIn>> mesh_field_stand_ins(const Field& field, const MeshParams& params = {});

/// The largest distance from a vertex of `from` to the surface of `to` (brute force over `to`'s triangles,
/// pruned by their bounding spheres) [m]; 0 if `from` has no vertices, +infinity if `to` has no triangles.
double max_vertex_distance_m(const TriangleMesh& from, const TriangleMesh& to);

}  // namespace cornfusion::sim
