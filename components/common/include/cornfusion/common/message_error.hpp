// Errors of the message helpers: one exception type with a code a stage can count.
#pragma once

#include <stdexcept>
#include <string>

namespace cornfusion::common {

/// Why a message could not be used. Stable names (to_string) become diagnostic counter names.
enum class MessageErrorCode {
  kZeroSize,             ///< width or height is 0 where data is required
  kTruncatedData,        ///< data holds fewer bytes than the header promises
  kInconsistentStep,     ///< point_step / row_step / step contradict the fields or the width
  kMissingField,         ///< a required PointCloud2 field (e.g. "x") is absent
  kBadField,             ///< a field's datatype, count or offset is invalid or unexpected
  kNonFinite,            ///< NaN / Inf where a finite value is required
  kUnsupportedEncoding,  ///< an Image encoding this helper does not handle
  kBigEndian,            ///< big-endian data (not supported)
  kBadIntrinsics,        ///< CameraInfo that is no usable pinhole camera
};

/// The stable snake_case name of a code, e.g. "truncated_data".
const char* to_string(MessageErrorCode code) noexcept;

/// Thrown by the helpers in cornfusion/common for malformed input; never UB, never a crash.
class MessageError : public std::runtime_error {
 public:
  MessageError(MessageErrorCode code, const std::string& what);
  MessageErrorCode code() const noexcept { return code_; }

 private:
  MessageErrorCode code_;
};

}  // namespace cornfusion::common
