// Errors of the segmentation backends: one exception type with a code a component can count.
#pragma once

#include <stdexcept>
#include <string>

namespace cornfusion::segmentation {

/// Why a backend could not start or could not use a frame. Stable names (to_string) become diagnostic
/// counter names in the Segmenter component.
enum class SegmentationErrorCode {
  kModelFile,      ///< the model file is missing, unreadable or not an ONNX model OpenCV can load
  kModelLayout,    ///< the model loads but is no YOLOv8-seg (head tensors, prototypes, class count)
  kClassMap,       ///< the class map file is missing, malformed or names no model class
  kEmptyImage,     ///< an input image with no pixels
  kWrongImageType, ///< an input image of an unexpected OpenCV type (e.g. not CV_8UC3 colour)
  kSizeMismatch,   ///< images of one frame that differ in size
};

/// The stable snake_case name of a code, e.g. "size_mismatch".
const char* to_string(SegmentationErrorCode code) noexcept;

class SegmentationError : public std::runtime_error {
 public:
  SegmentationError(SegmentationErrorCode code, const std::string& what);
  SegmentationErrorCode code() const noexcept { return code_; }

 private:
  SegmentationErrorCode code_;
};

}  // namespace cornfusion::segmentation
