# cornfusion_common: the ROS standard types as Eigen / OpenCV / PCL data, validated.
# Used by every component wrapper; no DDS entities, no runtime headers. The PCL adapter is its own
# header (pcl_conversions.hpp); nothing else here includes PCL.
cornfusion_library(cornfusion_common SHARED
  SOURCES src/message_error.cpp src/point_cloud2.cpp src/image.cpp src/camera_info.cpp src/pcl_conversions.cpp src/ros_names.cpp src/instances.cpp src/transform.cpp
  DEPS cornfusion_msgs Eigen3::Eigen opencv_core pcl_common)
