// PCL adapter: sensor_msgs/PointCloud2 <-> pcl::PointCloud. Include only where PCL is needed.
#pragma once

#include <cstddef>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "cornfusion/common/point_cloud2.hpp"

namespace cornfusion::common {

/// What a conversion did with points it could not keep.
struct PclConversionStats {
  std::size_t dropped_non_finite = 0;
};

/// The x, y, z of `msg` (any float x/y/z layout) into `out` (replaced, unorganised, is_dense).
/// @throws MessageError as read_xyz.
PclConversionStats to_pcl(const sensor_msgs::msg::PointCloud2& msg, pcl::PointCloud<pcl::PointXYZ>& out,
                          NonFinitePolicy policy = NonFinitePolicy::kDrop);
/// As above plus the "intensity" field (any numeric type). @throws MessageError kMissingField without it.
PclConversionStats to_pcl(const sensor_msgs::msg::PointCloud2& msg, pcl::PointCloud<pcl::PointXYZI>& out,
                          NonFinitePolicy policy = NonFinitePolicy::kDrop);

/// A float32 x, y, z cloud of `cloud` (height/width kept, so organised clouds stay organised).
sensor_msgs::msg::PointCloud2 from_pcl(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std_msgs::msg::Header& header);
/// A float32 x, y, z, intensity cloud of `cloud`.
sensor_msgs::msg::PointCloud2 from_pcl(const pcl::PointCloud<pcl::PointXYZI>& cloud, const std_msgs::msg::Header& header);

}  // namespace cornfusion::common
