// builtin_interfaces/Time <-> nanoseconds.
#pragma once

#include <cstdint>

#include "builtin_interfaces/msg/Time.h"

namespace cornfusion::common {

/// Nanoseconds since the epoch of the stamp's clock.
inline int64_t to_nanoseconds(const builtin_interfaces::msg::Time& t) {
  return static_cast<int64_t>(t.sec()) * 1000000000LL + static_cast<int64_t>(t.nanosec());
}

/// @pre ns >= 0 (ROS Time cannot hold negative stamps with nanosec in [0, 1e9)).
inline builtin_interfaces::msg::Time from_nanoseconds(int64_t ns) {
  builtin_interfaces::msg::Time t;
  t.sec(static_cast<int32_t>(ns / 1000000000LL));
  t.nanosec(static_cast<uint32_t>(ns % 1000000000LL));
  return t;
}

inline double to_seconds(const builtin_interfaces::msg::Time& t) {
  return static_cast<double>(t.sec()) + 1e-9 * static_cast<double>(t.nanosec());
}

}  // namespace cornfusion::common
