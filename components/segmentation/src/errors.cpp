#include "cornfusion/segmentation/errors.hpp"

namespace cornfusion::segmentation {

const char* to_string(SegmentationErrorCode code) noexcept {
  switch (code) {
    case SegmentationErrorCode::kModelFile: return "model_file";
    case SegmentationErrorCode::kModelLayout: return "model_layout";
    case SegmentationErrorCode::kClassMap: return "class_map";
    case SegmentationErrorCode::kEmptyImage: return "empty_image";
    case SegmentationErrorCode::kWrongImageType: return "wrong_image_type";
    case SegmentationErrorCode::kSizeMismatch: return "size_mismatch";
  }
  return "unknown";
}

SegmentationError::SegmentationError(SegmentationErrorCode code, const std::string& what)
    : std::runtime_error(what), code_(code) {}

}  // namespace cornfusion::segmentation
