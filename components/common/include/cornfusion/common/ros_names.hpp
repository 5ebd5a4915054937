// How ROS 2 names map onto DDS (as rmw_fastrtps and rmw_cyclonedds do it).
//   topic  /lidar/points                 <-> rt/lidar/points
//   type   sensor_msgs/msg/PointCloud2   <-> sensor_msgs::msg::dds_::PointCloud2_
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace cornfusion::common {

/// Whether `name` is a valid fully qualified ROS 2 topic name: starts with '/', tokens of
/// [A-Za-z0-9_] not starting with a digit, separated by single '/', no trailing '/'.
bool is_valid_ros_topic(std::string_view name) noexcept;

/// "rt/" + name without its leading '/'. @throws std::invalid_argument if !is_valid_ros_topic(name).
std::string dds_topic_name(std::string_view ros_topic);

/// The ROS topic of a DDS topic name, or nullopt if it is not a ROS topic ("rt/" prefix).
std::optional<std::string> ros_topic_name(std::string_view dds_topic);

/// "pkg/msg/Type" -> "pkg::msg::dds_::Type_". @throws std::invalid_argument for another shape.
std::string dds_type_name(std::string_view ros_type);

/// "pkg::msg::dds_::Type_" -> "pkg/msg/Type", or nullopt if it is not of that shape.
std::optional<std::string> ros_type_name(std::string_view dds_type);

}  // namespace cornfusion::common
