// The field's meshes in an Embree 3 scene, ray cast through the RayCaster interface.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cornfusion/sim/mesh.hpp"
#include "cornfusion/sim/ray_caster.hpp"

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
};

/// An Embree scene of triangle meshes. Each mesh becomes one Embree geometry; a mesh whose triangles all
/// carry one instance id, class and plant id (as mesh_field() makes them) can later be replaced by
/// update_object(). The scene keeps a copy of every mesh (labels and normals are looked up on hits).
///
/// Thread safety: cast() may run concurrently from several threads; update_object() must not run
/// concurrently with anything else on the same scene.
class EmbreeScene final : public RayCaster {
 public:
  /// Builds the scene (BVH build on at most options.build_threads threads). Empty meshes are skipped.
  /// @throws std::invalid_argument on an inconsistent mesh (TriangleMesh::check) or bad options;
  ///         std::runtime_error if Embree fails (device creation, out of memory).
  explicit EmbreeScene(const std::vector<TriangleMesh>& meshes, const EmbreeSceneOptions& options = {});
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

  /// Replaces the geometry of object `instance_id` by `mesh` (e.g. a leaf whose tip a gripper moved) and
  /// recommits the scene. An empty mesh hides the object; a later update brings it back.
  /// @throws std::invalid_argument if no geometry was built from a mesh of that one instance alone, or if
  ///         `mesh` is inconsistent or carries another instance id; std::runtime_error if Embree fails.
  void update_object(uint32_t instance_id, const TriangleMesh& mesh);

  /// The trace mode in use (kAuto resolved).
  TraceMode trace_mode() const;
  std::size_t geometry_count() const;
  std::size_t triangle_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cornfusion::sim
