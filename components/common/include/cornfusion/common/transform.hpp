// geometry_msgs/Transform <-> Eigen::Isometry3d, for the stages that read /tf_static or publish motions.
#pragma once

#include <optional>

#include <Eigen/Geometry>

#include "geometry_msgs/msg/Transform.h"

namespace cornfusion::common {

/// The rigid transform of a message, or nullopt if it is not one (a non-finite value, a quaternion of
/// norm < 1e-9). The quaternion is normalised.
std::optional<Eigen::Isometry3d> to_isometry(const geometry_msgs::msg::Transform& t);

/// The message of a rigid transform (quaternion from the rotation part).
geometry_msgs::msg::Transform to_transform_msg(const Eigen::Isometry3d& T);

}  // namespace cornfusion::common
