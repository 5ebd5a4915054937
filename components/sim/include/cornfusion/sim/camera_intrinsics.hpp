// The simulated camera's pinhole model as the pipeline's CameraIntrinsics (what /camera/color/camera_info carries:
// no distortion). For code that links cornfusion_common — the FieldSimulator component, tests, benchmarks; the
// simulator libraries themselves do not include it (cornfusion_common brings the message types).
#pragma once

#include <cstdint>

#include "cornfusion/common/camera_info.hpp"
#include "cornfusion/sim/camera.hpp"

namespace cornfusion::sim {

inline common::CameraIntrinsics to_camera_intrinsics(const PinholeIntrinsics& k) {
  common::CameraIntrinsics ci;
  ci.width = static_cast<uint32_t>(k.width);
  ci.height = static_cast<uint32_t>(k.height);
  ci.fx_px = k.fx_px;
  ci.fy_px = k.fy_px;
  ci.cx_px = k.cx_px;
  ci.cy_px = k.cy_px;
  return ci;
}

}  // namespace cornfusion::sim
