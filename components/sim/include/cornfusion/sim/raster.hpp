// A software z-buffer rasteriser of triangle meshes into pinhole views (raster_caster.hpp): per pixel,
// the triangle nearest along the ray through the pixel centre, as a ray caster would find it.
//
// Coverage is decided per pixel centre by the signs of the three edge functions (v_i x v_j) . r of
// the camera-frame vertices and the pixel's ray r = ((u - cx) / fx, (v - cy) / fy, 1), so no clipping
// is needed: a ray meets the triangle at t > 0 iff all three have the sign of det(v0, v1, v2). The
// cross products are formed in double, so edges sit within ~1e-4 px of where a ray caster puts them;
// v_j x v_i is exactly -(v_i x v_j), so shared edges leave no cracks (a pixel centre on an edge counts
// for both triangles). Depth is 1 / z = n . r / (n . v0), n = (v1 - v0) x (v2 - v0), affine in r and
// well conditioned for triangles seen edge-on. Triangles wholly behind the near plane (z <= 1e-4 m)
// are skipped; a triangle that crosses it is rasterised over the part in front; one that passes
// within 1 mm of the optical centre makes render() give up (the caller casts rays).
// Objects are split into chunks of at most 64 nearby triangles whose bounding boxes are culled
// against the view frustum; chunks are drawn near to far and skipped, as are single triangles, where
// a coarse depth buffer (4 x 4 pixel tiles) shows them hidden. SSE2 where available (scalar code
// otherwise: the same results). Back faces of closed objects (set_object()) are skipped. Objects may come
// with stand-ins (a level of detail): coarser meshes drawn instead of some of their triangles in views from
// which the difference spans at most half a pixel (StandIn). Cost over the default field with the simulator's
// stand-ins: ~4-8 ms per 640 x 480 view (bench_sim_frame). render_parallel() rasterises the same triangles along
// parallel lines (a sun shadow map's first hits, shadow_map.hpp).
//
// Same inputs, same keys: the raster is deterministic.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "cornfusion/sim/raster_caster.hpp"

namespace cornfusion::sim {

/// The triangles of numbered objects, ready to rasterise.
///
/// Thread safety: render() may run concurrently (per-thread scratch buffers, ~3 MB per thread at
/// 640 x 480); set_object() and commit() must not run concurrently with anything.
class TriangleRaster {
 public:
  /// What a key names: triangle `triangle` of object `object`, as given to set_object().
  struct Slot {
    uint32_t object = 0;
    uint32_t triangle = 0;
    uint32_t stand_in = 0;  ///< 0: the object's own triangle; k >= 1: a triangle of its stand-in k - 1 (set_object())
  };
  static constexpr uint32_t kNoKey = RasterCaster::kMissKey;

  /// A coarser mesh that render() draws instead of some of an object's triangles in views from which they
  /// lie far enough for the two to differ by at most kStandInTolerancePx: where error_m * f <= kStandInTolerancePx
  /// * (the distance from the view's origin to the bounding box of the triangles it replaces), f the view's
  /// larger focal length in pixels (a level of detail for the camera).
  struct StandIn {
    std::vector<uint32_t> replaces;  ///< the object's triangles it stands in for (indices); empty: all of them
    std::vector<Eigen::Vector3f> vertices;
    std::vector<std::array<uint32_t, 3>> triangles;
    bool closed = false;  ///< as set_object()'s
    /// No point of the triangles it replaces is farther than this from its surface and none of its points
    /// farther than this from theirs [m] (the caller's bound; EmbreeScene measures it).
    float error_m = 0.0f;
  };
  /// render()'s switch to a stand-in: its error spans at most this many pixels.
  static constexpr float kStandInTolerancePx = 0.5f;

  /// Sets (replaces) object `object`'s triangles (chunked now); empty `triangles` removes it. Takes
  /// effect at commit(). `closed`: no view sees the object's back faces first (a closed surface with
  /// its triangles wound outward, (v1 - v0) x (v2 - v0) pointing out, seen from outside:
  /// TriangleMesh::outward_closed), so render() skips triangles that clearly face away from the view
  /// (the same keys: the front faces cover those rays); false: every triangle counts (sheets).
  /// `stand_ins`: coarser meshes for far views, each for its own triangles of the object (the keys of theirs
  /// say so in slot().stand_in); render_parallel() ignores them (a shadow map stays the object's).
  /// @throws std::invalid_argument if object >= 2^31, an index is >= vertices.size() (the object's or a
  ///         stand-in's), a stand-in replaces a triangle that is not the object's or that another one
  ///         replaces, or an error_m is not finite and >= 0.
  void set_object(uint32_t object, const std::vector<Eigen::Vector3f>& vertices,
                  const std::vector<std::array<uint32_t, 3>>& triangles, bool closed = false,
                  const std::vector<StandIn>& stand_ins = {});

  /// Makes the objects set since the last commit() visible to render(); keys from earlier render()
  /// calls are invalid afterwards. Cost: O(total triangles) (the flat tables are rebuilt).
  void commit();

  /// Rasterises `view`: keys[v * width + u] = the key of the triangle nearest along pixel (u, v)'s ray
  /// (at a distance of at most max_range_m), kNoKey where there is none.
  /// @return false (keys unspecified) if width or height < 1, set_object() was called since the last
  ///         commit(), or a triangle passes within 1 mm of the optical centre.
  /// @pre keys points to width * height elements.
  bool render(const PinholeView& view, float max_range_m, uint32_t* keys) const;

  /// A grid of parallel lines (a shadow map's): line (i, j) runs along -d through
  /// (a0 + (i + 1/2) texel) e1 + (b0 + (j + 1/2) texel) e2; e1, e2, d orthonormal.
  struct ParallelGrid {
    Eigen::Vector3f e1 = Eigen::Vector3f::UnitX();
    Eigen::Vector3f e2 = Eigen::Vector3f::UnitY();
    Eigen::Vector3f d = Eigen::Vector3f::UnitZ();
    float a0 = 0.0f, b0 = 0.0f, texel_m = 1.0f;
  };

  /// The first hit of every line (i, j) of `grid` in [i0, i1) x [j0, j1) coming from +d, by
  /// rasterising the triangles orthographically (no rays): heights[(j - j0) * (i1 - i0) + (i - i0)] =
  /// the largest d . p over the triangles' points p on that line, -infinity where none is. Coverage is
  /// decided at the line in double precision (a line on an edge shared by two triangles meets both);
  /// triangles seen edge-on along d are skipped (a ray would graze them). The heights are a ray
  /// caster's up to float rounding (~1e-6 m) and ties at triangle edges.
  /// @return false (heights untouched) if set_object() was called since the last commit().
  /// @pre heights points to (i1 - i0) * (j1 - j0) elements; i0 <= i1, j0 <= j1.
  bool render_parallel(const ParallelGrid& grid, int i0, int i1, int j0, int j1, float* heights) const;

  /// The triangle of a key from render(). @pre key < slot_count().
  Slot slot(uint32_t key) const { return slots_[key]; }
  std::size_t slot_count() const { return slots_.size(); }
  std::size_t chunk_count() const { return chunks_.size(); }

 private:
  struct Chunk {
    Eigen::Vector3f lo = Eigen::Vector3f::Zero();  ///< bounding box, world
    Eigen::Vector3f hi = Eigen::Vector3f::Zero();
    uint32_t vertex_begin = 0;  ///< into Chunked::vertices, or (flat, a multiple of 4) into vx_, vy_, vz_
    uint32_t vertex_count = 0;
    uint32_t key_begin = 0;  ///< into corners_ and slots_
    uint32_t key_count = 0;
    bool cull_back_faces = false;  ///< set_object(closed)
    bool stand_in = false;         ///< a chunk of a stand-in (drawn where its lods_ entry is far)
    uint32_t lod = 0;              ///< into lods_: of a stand-in or of the triangles it replaces; 0 = neither (always drawn)
  };
  /// A stand-in: the bounding box (world) of the triangles it replaces, and its error.
  struct Lod {
    Eigen::Vector3f lo = Eigen::Vector3f::Zero();
    Eigen::Vector3f hi = Eigen::Vector3f::Zero();
    float error_m = 0.0f;
  };
  /// Triangles in chunks, with chunk-relative vertex and key ranges.
  struct Chunked {
    std::vector<Chunk> chunks;
    std::vector<Eigen::Vector3f> vertices;
    std::vector<std::array<uint16_t, 3>> corners;  ///< chunk-local vertex indices per triangle
    std::vector<uint32_t> triangles;               ///< per key: its triangle index (into the object's or the stand-in's)
  };
  /// The triangles all[subset[k]] in chunks of nearby triangles; Chunked::triangles keeps their indices into `all`.
  static Chunked chunked(const std::vector<Eigen::Vector3f>& vertices, const std::vector<std::array<uint32_t, 3>>& all,
                         const std::vector<uint32_t>& subset, bool closed);
  /// One object: its triangles in groups, each with its stand-in (or none).
  struct Object {
    struct Group {
      Chunked own;       ///< the object's triangles it holds
      Chunked stand_in;  ///< empty: none (own is always drawn)
      float error_m = 0.0f;
      uint32_t index = 0;  ///< 1 + the stand-in's index in set_object()'s stand_ins; 0: the triangles none replaces
    };
    std::vector<Group> groups;
  };
  std::vector<Object> objects_;  ///< index = object id
  std::vector<Lod> lods_;        ///< [0] unused; one per stand-in (rebuilt by commit())
  // All objects' chunks side by side (rebuilt by set_object()).
  std::vector<Chunk> chunks_;
  std::vector<float> vx_, vy_, vz_;  ///< chunk vertices (structure of arrays; each chunk's padded to 4)
  std::vector<std::array<uint16_t, 3>> corners_;
  std::vector<Slot> slots_;
  uint32_t max_chunk_vertices_ = 0;
  bool committed_ = true;
};

}  // namespace cornfusion::sim
