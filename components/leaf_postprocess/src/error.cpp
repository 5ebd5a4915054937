#include "cornfusion/leaf_postprocess/error.hpp"

namespace cornfusion::leaf_postprocess {

const char* to_string(PostprocessErrorCode code) noexcept {
  switch (code) {
    case PostprocessErrorCode::kBadMask: return "bad_mask";
    case PostprocessErrorCode::kBadBox: return "bad_box";
    case PostprocessErrorCode::kBadContour: return "bad_contour";
    case PostprocessErrorCode::kImageSizeMismatch: return "image_size_mismatch";
    case PostprocessErrorCode::kWrongDepthEncoding: return "wrong_depth_encoding";
    case PostprocessErrorCode::kBadFocal: return "bad_focal";
  }
  return "unknown";
}

}  // namespace cornfusion::leaf_postprocess
