// A hash (FNV-1a) of a simulated RGB-D frame's images, for the simulator benchmarks' --checksum: two builds that
// print the same checksums rendered the same frames bit for bit (optimisations meant to keep the outputs, the
// SSE2 and the CORNFUSION_SIM_NO_SIMD builds).
#pragma once

#include <cstddef>
#include <cstdint>

#include "cornfusion/sim/camera.hpp"

namespace cornfusion::bench {

/// FNV-1a over `bytes` bytes at `data`, continuing from `h`.
inline uint64_t fnv1a(const void* data, std::size_t bytes, uint64_t h = 1469598103934665603ull) {
  const auto* b = static_cast<const uint8_t*>(data);
  for (std::size_t i = 0; i < bytes; ++i) h = (h ^ b[i]) * 1099511628211ull;
  return h;
}

/// The frame's colour, depth, instance, class and true-depth images, in that order (they are continuous).
inline uint64_t frame_checksum(const sim::RgbdFrame& f) {
  uint64_t h = fnv1a(nullptr, 0);
  for (const cv::Mat* m : {&f.rgb8, &f.depth_mm, &f.instance_id, &f.object_class, &f.true_depth_m})
    h = fnv1a(m->ptr<uint8_t>(0), m->total() * m->elemSize(), h);
  return h;
}

/// The fields of `n` hits (not their padding bytes, which a copied hit need not carry).
inline uint64_t hits_checksum(const sim::RayHit* hits, std::size_t n) {
  uint64_t h = fnv1a(nullptr, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const sim::RayHit& r = hits[i];
    const uint8_t flags[2] = {static_cast<uint8_t>(r.hit), r.object_class};
    h = fnv1a(flags, sizeof flags, h);
    h = fnv1a(&r.distance_m, sizeof r.distance_m, h);
    h = fnv1a(r.normal_world.data(), 3 * sizeof(float), h);
    h = fnv1a(&r.instance_id, sizeof r.instance_id, h);
    h = fnv1a(&r.plant_id, sizeof r.plant_id, h);
  }
  return h;
}

}  // namespace cornfusion::bench
