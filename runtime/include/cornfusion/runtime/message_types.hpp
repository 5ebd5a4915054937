// Every message type of idl/ by ROS name, for code that handles topics of any type (recorder, player,
// bridges): type info for the erased Component API, the ROS 2 .msg definition, CDR (de)serialisation.
// Generated at build time from idl/ by runtime/tools/gen_message_types.py (library
// cornfusion_message_types); no Fast DDS header here.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cornfusion/runtime/type_info.hpp"

namespace cornfusion::runtime {

struct MessageType {
  const TypeInfo* info;  ///< type_info<T>() of the type
  /// The ROS 2 .msg text of the type followed by that of each type it uses (MCAP `ros2msg`, rosbag2):
  /// own text, then per dependency a line of 80 '=', "MSG: pkg/msg/Type" and its text.
  const char* definition;
  /// `message` (a T) as CDR bytes, 4-byte encapsulation header (CDR_LE) first, into `out` (resized).
  void (*serialize)(const void* message, std::vector<uint8_t>& out);
  /// A new T from CDR bytes (encapsulation header first).
  /// @throws std::runtime_error for bytes that are too short or do not decode.
  std::shared_ptr<const void> (*deserialize)(const uint8_t* data, std::size_t size);
};

/// Every message type of idl/, by ROS name ("sensor_msgs/msg/PointCloud2"). Generated.
const std::map<std::string, MessageType>& message_types();

/// The entry of `ros_name`, or null if it is not one of ours.
inline const MessageType* find_message_type(const std::string& ros_name) {
  const auto& t = message_types();
  const auto it = t.find(ros_name);
  return it == t.end() ? nullptr : &it->second;
}

}  // namespace cornfusion::runtime
