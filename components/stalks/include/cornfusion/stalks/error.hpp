// The one exception type of cornfusion_stalks: a code a component turns into a diagnostic counter
// (count(std::string("stalks_") + to_string(e.code()))) and a message naming what was wrong.
#pragma once

#include <stdexcept>
#include <string>

namespace cornfusion::stalks {

enum class StalksErrorCode {
  kInvalidParameter,  ///< a parameter outside its documented range (NaN included)
  kNonFinitePoint,    ///< NaN / Inf coordinate where finite points are required (dbscan())
  kSizeMismatch,      ///< per-point side input (mask ids) of another length than the points
  kBadUpVector,       ///< the up (anti-gravity) vector is zero or not finite
  kFileNotFound,      ///< read_cloud_file(): no such file
  kUnreadableFile,    ///< read_cloud_file(): exists but cannot be opened / read
  kBadFormat,         ///< read_cloud_file(): not a PCD / PLY / text cloud, or a malformed one
  kUnsupportedFormat, ///< read_cloud_file(): a variant we do not read (e.g. PCD binary_compressed)
};

/// The stable snake_case name of a code, e.g. "non_finite_point".
const char* to_string(StalksErrorCode code) noexcept;

class StalksError : public std::invalid_argument {
 public:
  StalksError(StalksErrorCode code, const std::string& what) : std::invalid_argument(what), code_(code) {}
  StalksErrorCode code() const noexcept { return code_; }

 private:
  StalksErrorCode code_;
};

}  // namespace cornfusion::stalks
