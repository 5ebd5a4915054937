// What a camera can ask of a scene besides single rays (ray_caster.hpp): a whole pinhole view's
// primary visibility at once (by rasterisation) and shadow rays that all run along one direction (from
// a shadow map). Both answer what ray casting would, up to float rounding, ties at triangle edges and,
// for the shadow map, occluders thinner than its texels. Implemented by EmbreeScene (scene.hpp);
// RgbdCamera uses it where the scene it is given implements it (CameraParams::visibility,
// CameraParams::shadow_method), and casts rays otherwise.
#pragma once

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "cornfusion/sim/ray_caster.hpp"

namespace cornfusion::sim {

/// A pinhole view: pixel (u, v) (centre at integer coordinates) looks along
/// R_world_optical * ((u - cx) / fx, (v - cy) / fy, 1) from origin_world.
struct PinholeView {
  int width = 0;
  int height = 0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  Eigen::Matrix3d R_world_optical = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin_world = Eigen::Vector3d::Zero();
};

/// A scene that can rasterise pinhole views and answer parallel shadow rays. Thread-safe for
/// concurrent const calls, like RayCaster.
class RasterCaster {
 public:
  /// rasterize(): nothing along the pixel's ray.
  static constexpr uint32_t kMissKey = 0xFFFFFFFFu;
  /// rasterize(): the raster cannot tell; resolve() casts the pixel's ray.
  static constexpr uint32_t kRayKey = 0xFFFFFFFEu;

  virtual ~RasterCaster() = default;

  /// Primary visibility of a whole view: keys[v * width + u] names the triangle nearest along the ray
  /// through pixel (u, v)'s centre (within max_range_m), or kMissKey / kRayKey. The keys are for
  /// resolve() on the same scene until it changes; they mean nothing else.
  /// @return false where this scene cannot rasterise the view (raster off, or a triangle passes through
  ///         the optical centre); keys are then unspecified and the caller casts rays.
  /// @pre keys points to width * height elements.
  /// @throws std::invalid_argument if max_range_m is not > 0.
  virtual bool rasterize(const PinholeView& view, float max_range_m, uint32_t* keys) const = 0;

  /// The hits of `n` rays whose triangles rasterize() found: what RayCaster::cast() reports for the
  /// same rays (the triangle intersected exactly, labels and normals as cast()), except at triangle
  /// edges, where the raster may have picked the neighbour. kRayKey rays (and rays that miss their
  /// key's triangle) are cast; kMissKey rays miss. Rays are meant to be the view's pixel rays.
  /// With `sun_direction_world` (unit; null: not wanted) also the shadow along it at each hit, where the
  /// scene knows it from what it keeps per triangle, without a query per point: sun_answers[i] =
  /// kSunLit, kSunShadowed, or kSunAsk (ask occluded_parallel() for the point: no such knowledge, a miss,
  /// or a ray that was cast). Where it answers lit or shadowed, occluded_parallel() for a shadow ray
  /// lifted off that point (by up to 4 mm, as RgbdCamera does) would say the same, up to the shadow
  /// map's tolerances.
  /// @pre origins, directions, keys and hits (and sun_answers, with a sun direction) point to n elements;
  ///      directions are unit vectors.
  /// @throws std::invalid_argument if max_range_m is not > 0.
  virtual void resolve(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* directions_world,
                       const uint32_t* keys, std::size_t n, float max_range_m, RayHit* hits,
                       const Eigen::Vector3f* sun_direction_world, uint8_t* sun_answers) const = 0;
  void resolve(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* directions_world, const uint32_t* keys,
               std::size_t n, float max_range_m, RayHit* hits) const {
    resolve(origins_world, directions_world, keys, n, max_range_m, hits, nullptr, nullptr);
  }
  static constexpr uint8_t kSunLit = 0;
  static constexpr uint8_t kSunShadowed = 1;
  static constexpr uint8_t kSunAsk = 2;

  /// Shadow rays that all run along `direction_world` (unit): blocked[i] as RayCaster::occluded()
  /// would say for origins_world[i], answered from a shadow map of the scene along that direction
  /// where the map is unambiguous and by rays elsewhere. receiver_normals_world[i] is the unit normal
  /// of the surface the origin was lifted off, on the side facing the direction; it tells the map the
  /// receiving surface from occluders.
  /// @pre the arrays point to n elements.
  /// @throws std::invalid_argument if max_range_m is not > 0.
  virtual void occluded_parallel(const Eigen::Vector3f& direction_world, const Eigen::Vector3f* origins_world,
                                 const Eigen::Vector3f* receiver_normals_world, std::size_t n, float max_range_m,
                                 uint8_t* blocked) const = 0;

};

}  // namespace cornfusion::sim
