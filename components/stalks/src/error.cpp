#include "cornfusion/stalks/error.hpp"

namespace cornfusion::stalks {

const char* to_string(StalksErrorCode code) noexcept {
  switch (code) {
    case StalksErrorCode::kInvalidParameter: return "invalid_parameter";
    case StalksErrorCode::kNonFinitePoint: return "non_finite_point";
    case StalksErrorCode::kSizeMismatch: return "size_mismatch";
    case StalksErrorCode::kBadUpVector: return "bad_up_vector";
    case StalksErrorCode::kFileNotFound: return "file_not_found";
    case StalksErrorCode::kUnreadableFile: return "unreadable_file";
    case StalksErrorCode::kBadFormat: return "bad_format";
    case StalksErrorCode::kUnsupportedFormat: return "unsupported_format";
  }
  return "unknown";
}

}  // namespace cornfusion::stalks
