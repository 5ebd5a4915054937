// The ROS 2 profile of MCAP (rosbag2's conventions): schema encoding "ros2msg", message encoding "cdr",
// the channel metadata "offered_qos_profiles" (a YAML list of the publishers' QoS, rclcpp's numbers).
// Plain library: no DDS, no runtime.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace cornfusion::recording {

inline constexpr const char* kRos2Profile = "ros2";
inline constexpr const char* kRos2SchemaEncoding = "ros2msg";
inline constexpr const char* kCdrEncoding = "cdr";
inline constexpr const char* kOfferedQosKey = "offered_qos_profiles";

/// The part of a QoS profile a bag keeps.
struct QosProfile {
  bool reliable = true;
  bool transient_local = false;
  bool keep_all = false;
  uint32_t depth = 10;
  bool operator==(const QosProfile& o) const {
    return reliable == o.reliable && transient_local == o.transient_local && keep_all == o.keep_all && depth == o.depth;
  }
};

/// rosbag2's YAML of `profiles` ("- history: 1\n  depth: 10\n  reliability: 1\n ..."): history 1 keep
/// last / 2 keep all, reliability 1 reliable / 2 best effort, durability 1 transient local / 2 volatile,
/// liveliness 1 automatic, unset durations as {sec: 9223372036, nsec: 854775807}. Empty list: "[]".
std::string offered_qos_profiles_yaml(const std::vector<QosProfile>& profiles);

/// The profiles of such a YAML text (other writers' too: keys in any order, unknown keys ignored).
/// Text that is not such a list: nullopt.
std::optional<std::vector<QosProfile>> parse_offered_qos_profiles(const std::string& yaml);

/// A publisher's QoS from our runtime's text form "reliable/keep_last(10)/volatile" (Qos::to_string()).
QosProfile qos_from_text(const std::string& text);

}  // namespace cornfusion::recording
