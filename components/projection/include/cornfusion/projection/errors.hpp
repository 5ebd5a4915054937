// Errors of the projection and screening stage: one exception type with a code the component counts.
#pragma once

#include <stdexcept>
#include <string>

namespace cornfusion::projection {

/// Why an input cannot be used. Stable names (to_string) become diagnostic counter names.
enum class ProjectionErrorCode {
  kBadIntrinsics,     ///< no usable pinhole camera (focal length <= 0, non-finite, unknown distortion ...)
  kBadExtrinsics,     ///< T_camera_lidar not finite or its rotation not orthonormal
  kDepthMismatch,     ///< depth image of another size or type than the camera's (CV_16UC1 mm or CV_32FC1 m)
  kInstanceMismatch,  ///< instances of another image size than the camera's
  kBadParameter,      ///< a ScreeningParams / ProjectionOptions field outside its range
};

/// "bad_intrinsics", "bad_extrinsics", "depth_mismatch", "instance_mismatch", "bad_parameter".
const char* to_string(ProjectionErrorCode code) noexcept;

class ProjectionError : public std::runtime_error {
 public:
  ProjectionError(ProjectionErrorCode code, const std::string& what) : std::runtime_error(what), code_(code) {}
  ProjectionErrorCode code() const noexcept { return code_; }

 private:
  ProjectionErrorCode code_;
};

}  // namespace cornfusion::projection
