// The field's meshes in an Embree 3 scene, ray cast through the RayCaster interface; for cameras also
// rasterised (TriangleRaster, raster.hpp) and with a sun shadow map (SunShadowMap, shadow_map.hpp)
// through the RasterCaster interface (raster_caster.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cornfusion/sim/mesh.hpp"
#include "cornfusion/sim/raster_caster.hpp"
#include "cornfusion/sim/ray_caster.hpp"
#include "cornfusion/sim/shadow_map.hpp"

namespace cornfusion::sim {

/// How cast() hands rays to Embree.
enum class TraceMode {
  kAuto,      ///< the widest packet the CPU runs natively (16 with AVX-512, else 8, 4), else single rays
  kSingle,    ///< rtcIntersect1 per ray
  kPacket4,   ///< rtcIntersect4 over consecutive rays
  kPacket8,   ///< rtcIntersect8
  kPacket16,  ///< rtcIntersect16
};

/// Scene construction and tracing options.
struct EmbreeSceneOptions {
  TraceMode trace = TraceMode::kAuto;
  /// Consecutive rays are coherent (a camera's rows): packet traversal can share work. Leave true for
  /// camera batches; false for scattered rays.
  bool coherent = true;
  /// BVH build quality: "low" (fast build, slower rays), "medium" (Embree's default), "high" (spatial splits).
  std::string build_quality = "medium";
  /// Build for frequent update_object() calls: a two-level BVH (Embree's dynamic scene), where an update
  /// rebuilds only the changed object and the top level, at some cost in ray speed. Off: an update
  /// rebuilds the whole BVH (see bench_sim_raycast for both figures).
  bool dynamic = false;
  /// Embree build threads; 1 keeps the simulator on one core (tracing always runs on the calling thread).
  int build_threads = 1;
  /// Interpolate the meshes' vertex normals (if they have them) into RayHit::normal_world.
  bool smooth_normals = true;
  /// Keep a TriangleRaster of the meshes for rasterize() / resolve() (memory: about 120 bytes per
  /// triangle, ~40 MB over the default field); off: rasterize() returns false and cameras cast rays.
  bool raster = true;
  /// The sun shadow map behind occluded_parallel() (shadow_map.hpp); texel_m = 0: no map (shadow
  /// rays). The map covers the scene's bounding box (4 bytes per texel: ~23 MB at 4 mm over the
  /// default field) and is built on the first occluded_parallel() call (or by prepare_shadow_map()):
  /// rasterised from the raster's triangles with options.raster (~0.13 s there), else by rays (~0.3 s).
  ShadowMapParams shadow_map;
  /// Camera stand-ins (the constructor's `stand_ins`): one is used only where no vertex of it or of its mesh
  /// lies farther than this from the other's surface [m]. resolve()'s sun answers on a stand-in come from the
  /// map of the meshes, and SunShadowMap::triangle() tells a shadowed triangle by an occluder >= 8.5 mm above
  /// its plane: a stand-in's error must stay below that, or its own mesh would shadow it. At 6 mm a stand-in
  /// is drawn from ~7.4 m on (640 x 480 D435 colour view). 0: no stand-ins.
  float stand_in_max_error_m = 0.006f;
};

/// An Embree scene of triangle meshes. Each mesh becomes one Embree geometry; a mesh whose triangles all
/// carry one instance id, class and plant id (as mesh_field() makes them) can later be replaced by
/// update_object(). The scene keeps a copy of every mesh (labels and normals are looked up on hits).
///
/// The raster (options.raster) and the shadow map (options.shadow_map) are kept in step with
/// update_object(): the raster's copy of the object is replaced (its flat tables are rebuilt: a few ms
/// over the default field), and the map's texels over the old and the new object are re-cast (the map
/// is dropped, to be rebuilt on next use, when the object leaves the bounding box it was built for).
/// The raster skips the back faces of meshes marked TriangleMesh::outward_closed (mesh_stalk()'s), and
/// draws the meshes' camera stand-ins (the constructor's third argument) where they are far enough.
///
/// Thread safety: cast(), occluded(), rasterize(), resolve() and occluded_parallel() may run
/// concurrently from several threads (resolve() calls with a sun direction take turns on a lock);
/// update_object() and prepare_shadow_map() must not run
/// concurrently with anything else on the same scene.
class EmbreeScene final : public RayCaster, public RasterCaster {
 public:
  /// Builds the scene (BVH build on at most options.build_threads threads). Empty meshes are skipped.
  /// `stand_ins`: empty, or per mesh its stand-ins (mesh_field_stand_ins()): coarser meshes of some of its
  /// triangles, with their labels, that the camera's raster draws instead where the view is far enough for
  /// the two to differ by at most TriangleRaster::kStandInTolerancePx. The error is measured here, both ways at
  /// the vertices (max_vertex_distance_m()); a stand-in is used where it is at most
  /// options.stand_in_max_error_m. Rays (the LiDAR, resolve()'s fallback rays) and the shadow map always see
  /// the meshes themselves.
  /// @throws std::invalid_argument on an inconsistent mesh (TriangleMesh::check) or bad options, if
  ///         stand_ins is neither empty nor of meshes.size(), or a stand-in is inconsistent, replaces a
  ///         triangle its mesh does not have, or does not carry the one instance, class and plant id of the
  ///         triangles it replaces; std::runtime_error if Embree fails (device creation, out of memory).
  explicit EmbreeScene(const std::vector<TriangleMesh>& meshes, const EmbreeSceneOptions& options = {},
                       const std::vector<std::vector<StandIn>>& stand_ins = {});
  ~EmbreeScene() override;
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;
  EmbreeScene(EmbreeScene&&) noexcept;
  EmbreeScene& operator=(EmbreeScene&&) noexcept;

  /// Casts n rays from t = 0 to max_range_m. A hit reports the distance along the direction (exact up to
  /// float rounding on the triangle), the unit normal facing the ray origin (interpolated if smooth normals
  /// are on and available, geometric otherwise) and the triangle's labels; a miss reports hit = false,
  /// instance_id 0, object_class 0, plant_id 0, distance_m = max_range_m.
  /// @pre origins, directions and hits point to n elements; directions are unit vectors (distances are in
  ///      units of the direction's length otherwise); n == 0 does nothing.
  /// @throws std::invalid_argument if max_range_m is not > 0 (NaN included).
  void cast(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* directions_world, std::size_t n,
            float max_range_m, RayHit* hits) const override;

  /// Occlusion only (Embree's rtcOccluded, in the same packets as cast()): blocked[i] = 1 where cast()
  /// would report a hit. Much cheaper than cast() for shadow rays.
  /// @throws std::invalid_argument if max_range_m is not > 0 (NaN included).
  void occluded(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* directions_world, std::size_t n,
                float max_range_m, uint8_t* blocked) const override;

  /// Rasterises the view (TriangleRaster::render()); false if options.raster is off or the raster
  /// gives up (a triangle through the optical centre).
  /// @throws std::invalid_argument if max_range_m is not > 0 (NaN included).
  bool rasterize(const PinholeView& view, float max_range_m, uint32_t* keys) const override;

  /// See RasterCaster::resolve(): each ray is intersected with its key's triangle (Moeller-Trumbore,
  /// float) and reported as cast() would; kRayKey rays, and rays that miss their triangle by more than
  /// rounding, are cast.
  /// @throws std::invalid_argument if max_range_m is not > 0 (NaN included).
  /// With a sun direction, from the map along it (the one occluded_parallel() uses; built here if there is
  /// none yet), per raster key, on the first pixel that shows it after the map or the raster changed:
  /// SunShadowMap::triangle() (lit or shadowed everywhere); where that is unsure (a shadow edge nearby),
  /// with edge_margin 0.5 and triangles of at most 17 lattice steps of 0.5 texel (else of 1 texel), the
  /// map's answers at a triangular lattice of its points (SunShadowMap::triangle_points(), shadow rays
  /// lifted 2.5 mm: the camera's lift at 5 m), and a pixel takes the answer of the lattice point nearest to
  /// it; else kSunAsk. Kept in the key's record (~2-10 k instructions per key on first sight, ~0.2 s over the
  /// default field's first view; then ~15 a pixel, four pixels a step).
  /// kSunAsk everywhere without a raster or a map for that direction. Calls with a sun direction hold a
  /// lock (they run one at a time).
  void resolve(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* directions_world, const uint32_t* keys,
               std::size_t n, float max_range_m, RayHit* hits, const Eigen::Vector3f* sun_direction_world,
               uint8_t* sun_answers) const override;
  using RasterCaster::resolve;

  /// See RasterCaster::occluded_parallel(). With options.shadow_map.texel_m > 0 the first direction
  /// asked (or the one given to prepare_shadow_map()) gets a SunShadowMap, built on that call; rays
  /// along another direction, rays the map is unsure of and all rays without a map go to occluded().
  /// @throws std::invalid_argument if max_range_m is not > 0 (NaN included).
  void occluded_parallel(const Eigen::Vector3f& direction_world, const Eigen::Vector3f* origins_world,
                         const Eigen::Vector3f* receiver_normals_world, std::size_t n, float max_range_m,
                         uint8_t* blocked) const override;

  /// (Re)builds the shadow map for `direction_world` now (~0.13 s over the default field at 4 mm).
  /// No-op if options.shadow_map.texel_m is 0.
  /// @throws std::invalid_argument if the direction is not finite and non-zero.
  void prepare_shadow_map(const Eigen::Vector3f& direction_world);

  /// The direction of the shadow map, if one has been built (occluded_parallel() answers it from the
  /// map); false otherwise.
  bool shadow_map_direction(Eigen::Vector3f* direction_world) const;

  /// Replaces the geometry of object `instance_id` by `mesh` (e.g. a leaf whose tip a gripper moved) and
  /// recommits the scene (and keeps the raster and shadow map in step, see the class comment). An empty
  /// mesh hides the object; a later update brings it back. The object's stand-in is dropped (the camera
  /// draws the new mesh at every distance).
  /// @throws std::invalid_argument if no geometry was built from a mesh of that one instance alone, or if
  ///         `mesh` is inconsistent or carries another instance id; std::runtime_error if Embree fails.
  void update_object(uint32_t instance_id, const TriangleMesh& mesh);

  /// The trace mode in use (kAuto resolved).
  TraceMode trace_mode() const;
  std::size_t geometry_count() const;
  std::size_t triangle_count() const;
  /// How many camera stand-ins are in use (see the constructor), and their largest error [m].
  std::size_t stand_in_count() const;
  double stand_in_max_error_m() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cornfusion::sim
