// Errors of the leaf post-processing stages: one exception type with a code a component can count.
#pragma once

#include <stdexcept>
#include <string>

namespace cornfusion::leaf_postprocess {

/// Why an input could not be used. Stable names (to_string) become diagnostic counter names.
enum class PostprocessErrorCode {
  kBadMask,              ///< an instance's mask is not CV_8UC1 of its box's size
  kBadBox,               ///< an instance's box is not inside the image, or the image size is not > 0
  kBadContour,           ///< a non-finite vertex, or one beyond kMaxCoordinatePx
  kImageSizeMismatch,    ///< the depth image and the instances' image differ in size
  kWrongDepthEncoding,   ///< depth is not CV_16UC1 (16UC1, millimetres)
  kBadFocal,             ///< fx / fy not finite and > 0, or a non-finite principal point
};

/// The stable snake_case name of a code, e.g. "image_size_mismatch".
const char* to_string(PostprocessErrorCode code) noexcept;

/// Thrown by the leaf_postprocess functions for input they cannot use; never UB, never a crash.
class PostprocessError : public std::runtime_error {
 public:
  PostprocessError(PostprocessErrorCode code, const std::string& what)
      : std::runtime_error(what), code_(code) {}
  PostprocessErrorCode code() const noexcept { return code_; }

 private:
  PostprocessErrorCode code_;
};

/// Contour coordinates must lie in [-kMaxCoordinatePx, kMaxCoordinatePx] (1e6 px: a thousand times a
/// camera image, and what the integer polygon engine holds at 1/1024 px without 128-bit arithmetic).
inline constexpr double kMaxCoordinatePx = 1.0e6;

}  // namespace cornfusion::leaf_postprocess
