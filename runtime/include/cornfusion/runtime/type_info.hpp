// What the runtime knows about a message type: its names and its Fast DDS type support.
// type_info<T>() exists for every type generated from idl/ (build-tree header included below).
#pragma once

#include <typeindex>

namespace eprosima::fastdds::dds {
class TopicDataType;
}  // namespace eprosima::fastdds::dds

namespace cornfusion::runtime {

struct TypeInfo {
  const char* ros_name;  ///< "sensor_msgs/msg/PointCloud2"
  const char* dds_name;  ///< "sensor_msgs::msg::dds_::PointCloud2_"
  /// A new Fast DDS type support object (the caller owns it; TypeSupport takes it).
  eprosima::fastdds::dds::TopicDataType* (*create_type_support)();
  std::type_index cpp_type;
};

/// The TypeInfo of message type T. Only declared here; specialised for every generated message.
template <typename T>
const TypeInfo& type_info();

}  // namespace cornfusion::runtime

#include "cornfusion/msgs/type_info_specializations.hpp"
