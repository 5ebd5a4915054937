#include <cmath>
#include <stdexcept>
#include <string>

#include "cornfusion/sync/synchronizer.hpp"

namespace cornfusion::sync {
namespace {

void check(bool ok, const char* field, const std::string& why) {
  if (!ok) throw std::invalid_argument(std::string("SyncParams.") + field + ": " + why);
}

void in_range(double v, double lo, double hi, bool lo_exclusive, const char* field) {
  const bool ok = std::isfinite(v) && (lo_exclusive ? v > lo : v >= lo) && v <= hi;
  check(ok, field, "value " + std::to_string(v) + " outside " + (lo_exclusive ? "(" : "[") + std::to_string(lo) +
                       ", " + std::to_string(hi) + "]");
}

}  // namespace

void validate(const SyncParams& p) {
  in_range(p.camera_tolerance_s, 0.0, 1.0, false, "camera_tolerance_s");
  in_range(p.lidar_time_offset_s, -1.0, 1.0, false, "lidar_time_offset_s");
  in_range(p.camera_time_offset_s, -1.0, 1.0, false, "camera_time_offset_s");
  in_range(p.imu_time_offset_s, -1.0, 1.0, false, "imu_time_offset_s");
  in_range(p.timeout_s, 0.0, 10.0, true, "timeout_s");
  in_range(p.imu_max_gap_s, 0.0, 1.0, true, "imu_max_gap_s");
  in_range(p.reset_jump_s, 0.0, 1e6, true, "reset_jump_s");
  in_range(p.max_pending_references, 1, 100, false, "max_pending_references");
  in_range(p.max_camera_frames, 1, 1000, false, "max_camera_frames");
  in_range(p.max_imu_samples, 2, 100000, false, "max_imu_samples");
  in_range(p.max_partial_camera_frames, 1, 1000, false, "max_partial_camera_frames");
}

std::string flags_to_string(uint32_t flags) {
  static const char* const kNames[] = {"camera_missing", "timeout", "no_previous", "imu_incomplete", "imu_gap"};
  std::string s;
  for (uint32_t i = 0; i < 5; ++i) {
    if (flags & (1u << i)) s += (s.empty() ? "" : "|") + std::string(kNames[i]);
  }
  return s;
}

const char* to_string(Admission a) noexcept {
  switch (a) {
    case Admission::kAccepted: return "accepted";
    case Admission::kDuplicate: return "duplicate";
    case Admission::kOutOfOrder: return "out_of_order";
    case Admission::kLate: return "late";
    case Admission::kReset: return "reset";
  }
  return "accepted";
}

}  // namespace cornfusion::sync
