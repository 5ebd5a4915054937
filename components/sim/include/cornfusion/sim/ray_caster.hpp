// The one thing the sensor models need from the scene: cast rays, get what they hit.
// Implemented by the Embree scene (scene.hpp); tests may implement it analytically.
#pragma once

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

namespace cornfusion::sim {

/// What a ray hit. instance_id 0 = nothing / sky.
struct RayHit {
  bool hit = false;
  float distance_m = 0.0f;         ///< along the (unit) direction
  Eigen::Vector3f normal_world{0.0f, 0.0f, 1.0f};  ///< unit, facing the ray origin
  uint32_t instance_id = 0;        ///< unique per leaf / stalk / soil patch in the field
  uint8_t object_class = 0;        ///< corn_msgs ObjectClass: 0 unknown/soil, 1 leaf, 2 stalk
  uint32_t plant_id = 0;           ///< 0 = not part of a plant
};

/// A scene that can be ray cast. Thread-safe for concurrent const calls.
class RayCaster {
 public:
  virtual ~RayCaster() = default;
  /// Casts `n` rays (origins and unit directions in the world frame) up to max_range_m.
  /// @pre origins, directions and hits point to n elements.
  virtual void cast(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* directions_world, std::size_t n,
                    float max_range_m, RayHit* hits) const = 0;

  /// Whether each of `n` rays hits anything before max_range_m (blocked[i] = 1, else 0): the same
  /// answer as cast()'s RayHit::hit, but a scene may stop at the first hit and skip the labels
  /// (shadow rays). The default casts the rays.
  /// @pre origins, directions and blocked point to n elements.
  virtual void occluded(const Eigen::Vector3f* origins_world, const Eigen::Vector3f* directions_world, std::size_t n,
                        float max_range_m, uint8_t* blocked) const {
    constexpr std::size_t kChunk = 256;
    RayHit hits[kChunk];
    for (std::size_t i0 = 0; i0 < n; i0 += kChunk) {
      const std::size_t m = n - i0 < kChunk ? n - i0 : kChunk;
      cast(origins_world + i0, directions_world + i0, m, max_range_m, hits);
      for (std::size_t i = 0; i < m; ++i) blocked[i0 + i] = hits[i].hit ? 1 : 0;
    }
  }
};

}  // namespace cornfusion::sim
