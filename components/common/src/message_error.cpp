#include "cornfusion/common/message_error.hpp"

namespace cornfusion::common {

const char* to_string(MessageErrorCode code) noexcept {
  switch (code) {
    case MessageErrorCode::kZeroSize: return "zero_size";
    case MessageErrorCode::kTruncatedData: return "truncated_data";
    case MessageErrorCode::kInconsistentStep: return "inconsistent_step";
    case MessageErrorCode::kMissingField: return "missing_field";
    case MessageErrorCode::kBadField: return "bad_field";
    case MessageErrorCode::kNonFinite: return "non_finite";
    case MessageErrorCode::kUnsupportedEncoding: return "unsupported_encoding";
    case MessageErrorCode::kBigEndian: return "big_endian";
    case MessageErrorCode::kBadIntrinsics: return "bad_intrinsics";
  }
  return "unknown";
}

MessageError::MessageError(MessageErrorCode code, const std::string& what)
    : std::runtime_error(std::string(to_string(code)) + ": " + what), code_(code) {}

}  // namespace cornfusion::common
