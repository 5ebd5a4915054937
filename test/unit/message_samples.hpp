// Non-trivial sample values of every message type, for round-trip and interop tests.
#pragma once

#include <cstdint>
#include <string>

#include "builtin_interfaces/msg/TimePubSubTypes.h"
#include "corn_msgs/msg/CornFeaturePubSubTypes.h"
#include "corn_msgs/msg/CornFeaturesPubSubTypes.h"
#include "corn_msgs/msg/DiagnosticCounterPubSubTypes.h"
#include "corn_msgs/msg/GroundTruthObjectPubSubTypes.h"
#include "corn_msgs/msg/GroundTruthPubSubTypes.h"
#include "corn_msgs/msg/HullFeaturesPubSubTypes.h"
#include "corn_msgs/msg/Instance2DPubSubTypes.h"
#include "corn_msgs/msg/InstanceArrayPubSubTypes.h"
#include "corn_msgs/msg/MotionEstimatePubSubTypes.h"
#include "corn_msgs/msg/ObjectWeightPubSubTypes.h"
#include "corn_msgs/msg/RowLinePubSubTypes.h"
#include "corn_msgs/msg/RowLinesPubSubTypes.h"
#include "corn_msgs/msg/StalkPubSubTypes.h"
#include "corn_msgs/msg/StalkArrayPubSubTypes.h"
#include "corn_msgs/msg/StalkTrackPubSubTypes.h"
#include "corn_msgs/msg/StalkTracksPubSubTypes.h"
#include "corn_msgs/msg/ObjectClassPubSubTypes.h"
#include "corn_msgs/msg/ObjectPointsArrayPubSubTypes.h"
#include "corn_msgs/msg/ObjectPointsPubSubTypes.h"
#include "corn_msgs/msg/SensorMotionPubSubTypes.h"
#include "corn_msgs/msg/StageDiagnosticsPubSubTypes.h"
#include "geometry_msgs/msg/Point32PubSubTypes.h"
#include "geometry_msgs/msg/PointPubSubTypes.h"
#include "geometry_msgs/msg/PolygonPubSubTypes.h"
#include "geometry_msgs/msg/PosePubSubTypes.h"
#include "geometry_msgs/msg/QuaternionPubSubTypes.h"
#include "geometry_msgs/msg/TransformPubSubTypes.h"
#include "geometry_msgs/msg/TransformStampedPubSubTypes.h"
#include "geometry_msgs/msg/Vector3PubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"
#include "sensor_msgs/msg/CameraInfoPubSubTypes.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"
#include "sensor_msgs/msg/ImuPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"
#include "sensor_msgs/msg/PointFieldPubSubTypes.h"
#include "sensor_msgs/msg/RegionOfInterestPubSubTypes.h"
#include "std_msgs/msg/HeaderPubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"

namespace cornfusion::test {

// Each sample(seed) differs per seed, has every field set to a non-default value and non-empty
// sequences, so a dropped or reordered field cannot go unnoticed.
inline builtin_interfaces::msg::Time sample_time(int s) {
  builtin_interfaces::msg::Time t;
  t.sec(1700000000 + s);
  t.nanosec(123456789u + static_cast<uint32_t>(s));
  return t;
}
inline std_msgs::msg::Header sample_header(int s) {
  std_msgs::msg::Header h;
  h.stamp(sample_time(s));
  h.frame_id("frame_" + std::to_string(s));
  return h;
}
inline geometry_msgs::msg::Point sample_point(int s) {
  geometry_msgs::msg::Point p;
  p.x(0.1 + s);
  p.y(-2.5 * s - 0.3);
  p.z(1e-3 * s + 7.25);
  return p;
}
inline geometry_msgs::msg::Point32 sample_point32(int s) {
  geometry_msgs::msg::Point32 p;
  p.x(0.5f + static_cast<float>(s));
  p.y(-1.25f * static_cast<float>(s));
  p.z(3.0f);
  return p;
}
inline geometry_msgs::msg::Vector3 sample_vector3(int s) {
  geometry_msgs::msg::Vector3 v;
  v.x(1.5 * s + 0.01);
  v.y(-0.75);
  v.z(9.80665 + s);
  return v;
}
inline geometry_msgs::msg::Quaternion sample_quaternion(int s) {
  geometry_msgs::msg::Quaternion q;
  q.x(0.1 * s);
  q.y(0.2);
  q.z(-0.3);
  q.w(0.9);
  return q;
}
inline geometry_msgs::msg::Pose sample_pose(int s) {
  geometry_msgs::msg::Pose p;
  p.position(sample_point(s));
  p.orientation(sample_quaternion(s + 1));
  return p;
}
inline geometry_msgs::msg::Transform sample_transform(int s) {
  geometry_msgs::msg::Transform t;
  t.translation(sample_vector3(s));
  t.rotation(sample_quaternion(s + 2));
  return t;
}
inline geometry_msgs::msg::TransformStamped sample_transform_stamped(int s) {
  geometry_msgs::msg::TransformStamped t;
  t.header(sample_header(s));
  t.child_frame_id("child_" + std::to_string(s));
  t.transform(sample_transform(s + 3));
  return t;
}
inline geometry_msgs::msg::Polygon sample_polygon(int s) {
  geometry_msgs::msg::Polygon p;
  for (int i = 0; i < 3 + s; ++i) p.points().push_back(sample_point32(i + s));
  return p;
}
inline tf2_msgs::msg::TFMessage sample_tf_message(int s) {
  tf2_msgs::msg::TFMessage m;
  for (int i = 0; i < 3; ++i) m.transforms().push_back(sample_transform_stamped(s + i));
  return m;
}
inline rosgraph_msgs::msg::Clock sample_clock(int s) {
  rosgraph_msgs::msg::Clock c;
  c.clock(sample_time(s));
  return c;
}
inline sensor_msgs::msg::PointField sample_point_field(int s) {
  sensor_msgs::msg::PointField f;
  f.name("field_" + std::to_string(s));
  f.offset(4u * static_cast<uint32_t>(s));
  f.datatype(sensor_msgs::msg::PointField_Constants::FLOAT32);
  f.count(1);
  return f;
}
inline sensor_msgs::msg::PointCloud2 sample_point_cloud2(int s) {
  sensor_msgs::msg::PointCloud2 m;
  m.header(sample_header(s));
  m.height(2);
  m.width(3);
  for (int i = 0; i < 4; ++i) m.fields().push_back(sample_point_field(i));
  m.is_bigendian(false);
  m.point_step(16);
  m.row_step(48);
  for (int i = 0; i < 96; ++i) m.data().push_back(static_cast<uint8_t>(i * 7 + s));
  m.is_dense(true);
  return m;
}
inline sensor_msgs::msg::Image sample_image(int s) {
  sensor_msgs::msg::Image m;
  m.header(sample_header(s));
  m.height(3);
  m.width(5);
  m.encoding("rgb8");
  m.is_bigendian(0);
  m.step(16);
  for (int i = 0; i < 48; ++i) m.data().push_back(static_cast<uint8_t>(255 - i - s));
  return m;
}
inline sensor_msgs::msg::RegionOfInterest sample_roi(int s) {
  sensor_msgs::msg::RegionOfInterest r;
  r.x_offset(10u + static_cast<uint32_t>(s));
  r.y_offset(20);
  r.height(30);
  r.width(40);
  r.do_rectify(true);
  return r;
}
inline sensor_msgs::msg::CameraInfo sample_camera_info(int s) {
  sensor_msgs::msg::CameraInfo m;
  m.header(sample_header(s));
  m.height(480);
  m.width(640);
  m.distortion_model("plumb_bob");
  m.d({0.1, -0.2, 0.001, -0.002, 0.05});
  m.k({615.0 + s, 0.0, 320.5, 0.0, 616.0, 240.5, 0.0, 0.0, 1.0});
  m.r({1, 0, 0, 0, 1, 0, 0, 0, 1});
  m.p({615.0, 0.0, 320.5, 0.1, 0.0, 616.0, 240.5, 0.2, 0.0, 0.0, 1.0, 0.3});
  m.binning_x(1);
  m.binning_y(2);
  m.roi(sample_roi(s));
  return m;
}
inline sensor_msgs::msg::Imu sample_imu(int s) {
  sensor_msgs::msg::Imu m;
  m.header(sample_header(s));
  m.orientation(sample_quaternion(s));
  m.angular_velocity(sample_vector3(s));
  m.linear_acceleration(sample_vector3(s + 5));
  for (int i = 0; i < 9; ++i) {
    m.orientation_covariance()[i] = 0.01 * (i + 1);
    m.angular_velocity_covariance()[i] = 0.02 * (i + 1) + s;
    m.linear_acceleration_covariance()[i] = -0.03 * (i + 1);
  }
  return m;
}
inline corn_msgs::msg::ObjectClass sample_object_class(int s) {
  corn_msgs::msg::ObjectClass c;
  c.object_class(corn_msgs::msg::ObjectClass_Constants::LEAF);
  c.name("leaf_" + std::to_string(s));
  return c;
}
inline corn_msgs::msg::Instance2D sample_instance(int s) {
  corn_msgs::msg::Instance2D m;
  m.id(static_cast<uint32_t>(100 + s));
  m.object_class(corn_msgs::msg::ObjectClass_Constants::STALK);
  m.score(0.875f);
  m.box(sample_roi(s));
  m.contours().push_back(sample_polygon(s));
  m.contours().push_back(sample_polygon(s + 1));
  m.fragment_ids({1u, 2u, static_cast<uint32_t>(s)});
  m.mask(sample_image(s));
  return m;
}
inline corn_msgs::msg::InstanceArray sample_instance_array(int s) {
  corn_msgs::msg::InstanceArray m;
  m.header(sample_header(s));
  m.image_width(640);
  m.image_height(480);
  m.source("oracle");
  for (int i = 0; i < 3; ++i) m.instances().push_back(sample_instance(s + i));
  return m;
}
inline corn_msgs::msg::ObjectPoints sample_object_points(int s) {
  corn_msgs::msg::ObjectPoints m;
  m.instance_id(static_cast<uint32_t>(7 + s));
  m.object_class(corn_msgs::msg::ObjectClass_Constants::LEAF);
  m.lidar_points(sample_point_cloud2(s));
  m.depth_points(sample_point_cloud2(s + 1));
  return m;
}
inline corn_msgs::msg::ObjectPointsArray sample_object_points_array(int s) {
  corn_msgs::msg::ObjectPointsArray m;
  m.header(sample_header(s));
  for (int i = 0; i < 2; ++i) m.objects().push_back(sample_object_points(s + i));
  return m;
}
inline corn_msgs::msg::SensorMotion sample_sensor_motion(int s) {
  corn_msgs::msg::SensorMotion m;
  m.sensor(s % 2 ? "lidar" : "depth");
  m.frame_id("lidar_link");
  m.status(corn_msgs::msg::SensorMotion_Constants::STATUS_NOT_CONVERGED);
  m.motion(sample_transform(s));
  m.rotation_rad(sample_vector3(s + 1));
  m.rotation_error_rad(sample_vector3(s + 2));
  m.score(-123.5 + s);
  m.iterations(17);
  m.points(4096);
  m.weight(0.625);
  return m;
}
inline corn_msgs::msg::MotionEstimate sample_motion_estimate(int s) {
  corn_msgs::msg::MotionEstimate m;
  m.header(sample_header(s));
  m.previous_stamp(sample_time(s - 1));
  m.imu_rotation_rad(sample_vector3(s));
  m.imu_samples(20);
  m.sensors().push_back(sample_sensor_motion(s));
  m.sensors().push_back(sample_sensor_motion(s + 1));
  m.fusion_mode("inverse_error");
  for (int i = 0; i < 2; ++i) {
    corn_msgs::msg::ObjectWeight w;
    w.instance_id(static_cast<uint32_t>(256 * (s + i)));
    w.lidar_weight(0.25 + 0.5 * i);
    w.depth_weight(0.75 - 0.5 * i);
    w.fusion_case(corn_msgs::msg::ObjectWeight_Constants::CASE_DEPTH_ONLY);
    m.objects().push_back(w);
  }
  m.base_link_motion(sample_transform(s + 3));
  m.base_link_motion_status(corn_msgs::msg::MotionEstimate_Constants::BASE_ROTATION_ONLY);
  return m;
}
inline corn_msgs::msg::HullFeatures sample_hull(int s) {
  corn_msgs::msg::HullFeatures h;
  h.left(sample_point(s));
  h.right(sample_point(s + 1));
  h.top(sample_point(s + 2));
  h.bottom(sample_point(s + 3));
  h.left_distance_m(0.167 + s);
  h.right_distance_m(0.1926);
  h.top_distance_m(-0.0192);
  h.bottom_distance_m(0.2871);
  h.hull(sample_polygon(s).points());
  h.alpha(0.05);
  return h;
}
inline corn_msgs::msg::CornFeature sample_corn_feature(int s) {
  corn_msgs::msg::CornFeature f;
  f.id(static_cast<uint32_t>(s));
  f.track_id(42);
  f.object_class(corn_msgs::msg::ObjectClass_Constants::LEAF);
  f.plant_id(3);
  f.mean_distance_m(0.4687 + s);
  f.centroid(sample_point(s));
  f.range_m(0.55);
  f.lateral_m(-0.3);
  f.diameter_m(0.025);
  f.hull(sample_hull(s));
  f.confidence(0.9);
  f.lidar_weight(0.35);
  f.lidar_points(12);
  f.depth_points(250);
  f.flags(corn_msgs::msg::CornFeature_Constants::FLAG_FEW_POINTS);
  f.fragment_ids({4u, 5u});
  return f;
}
inline corn_msgs::msg::CornFeatures sample_corn_features(int s) {
  corn_msgs::msg::CornFeatures m;
  m.header(sample_header(s));
  m.leaves().push_back(sample_corn_feature(s));
  m.leaves().push_back(sample_corn_feature(s + 1));
  m.stalks().push_back(sample_corn_feature(s + 2));
  return m;
}
inline corn_msgs::msg::StageDiagnostics sample_stage_diagnostics(int s) {
  corn_msgs::msg::StageDiagnostics m;
  m.header(sample_header(s));
  m.stage("/cornfusion/screening");
  m.level(corn_msgs::msg::StageDiagnostics_Constants::WARN);
  m.message("3 malformed clouds");
  m.frames_in(1000);
  m.frames_out(997);
  m.dropped(3);
  m.errors(1);
  m.latency_last_ms(2.5);
  m.latency_mean_ms(2.25);
  m.latency_max_ms(9.75);
  corn_msgs::msg::DiagnosticCounter c;
  c.name("malformed_cloud");
  c.value(3);
  m.counters().push_back(c);
  c.name("empty_contour");
  c.value(18446744073709551615ull);
  m.counters().push_back(c);
  return m;
}
inline corn_msgs::msg::GroundTruthObject sample_truth_object(int s) {
  corn_msgs::msg::GroundTruthObject o;
  o.instance_id(static_cast<uint32_t>(1000 + s));
  o.object_class(corn_msgs::msg::ObjectClass_Constants::STALK);
  o.plant_id(8);
  o.visible_pixels(1234);
  o.mean_distance_m(1.243);
  o.centroid(sample_point(s));
  o.hull(sample_hull(s));
  return o;
}
inline corn_msgs::msg::GroundTruth sample_ground_truth(int s) {
  corn_msgs::msg::GroundTruth m;
  m.header(sample_header(s));
  m.robot_pose(sample_pose(s));
  m.scenario("field_row");
  m.site(4);
  m.objects().push_back(sample_truth_object(s));
  m.objects().push_back(sample_truth_object(s + 1));
  return m;
}

}  // namespace cornfusion::test
