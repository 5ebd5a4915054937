// Every message type: CDR round trip through its Fast DDS type support, ROS 2 type naming, wire bytes.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "cornfusion/common/ros_names.hpp"
#include "message_samples.hpp"

namespace cornfusion::test {
namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

template <typename Msg, typename PubSub>
struct Case {
  using MsgT = Msg;
  using PubSubT = PubSub;
};

// The sample builder and ROS name of each type under test.
template <typename Msg> Msg sample(int s);
template <typename Msg> const char* ros_type();
#define CORNFUSION_CASE(NS, T, FN)                          \
  template <> NS::T sample<NS::T>(int s) { return FN(s); } \
  template <> const char* ros_type<NS::T>() { return #NS "/" #T; }
// "#NS" gives "builtin_interfaces::msg": rewrite to "builtin_interfaces/msg" below.
CORNFUSION_CASE(builtin_interfaces::msg, Time, sample_time)
CORNFUSION_CASE(std_msgs::msg, Header, sample_header)
CORNFUSION_CASE(rosgraph_msgs::msg, Clock, sample_clock)
CORNFUSION_CASE(geometry_msgs::msg, Point, sample_point)
CORNFUSION_CASE(geometry_msgs::msg, Point32, sample_point32)
CORNFUSION_CASE(geometry_msgs::msg, Vector3, sample_vector3)
CORNFUSION_CASE(geometry_msgs::msg, Quaternion, sample_quaternion)
CORNFUSION_CASE(geometry_msgs::msg, Pose, sample_pose)
CORNFUSION_CASE(geometry_msgs::msg, Transform, sample_transform)
CORNFUSION_CASE(geometry_msgs::msg, TransformStamped, sample_transform_stamped)
CORNFUSION_CASE(geometry_msgs::msg, Polygon, sample_polygon)
CORNFUSION_CASE(tf2_msgs::msg, TFMessage, sample_tf_message)
CORNFUSION_CASE(sensor_msgs::msg, PointField, sample_point_field)
CORNFUSION_CASE(sensor_msgs::msg, PointCloud2, sample_point_cloud2)
CORNFUSION_CASE(sensor_msgs::msg, Image, sample_image)
CORNFUSION_CASE(sensor_msgs::msg, RegionOfInterest, sample_roi)
CORNFUSION_CASE(sensor_msgs::msg, CameraInfo, sample_camera_info)
CORNFUSION_CASE(sensor_msgs::msg, Imu, sample_imu)
CORNFUSION_CASE(corn_msgs::msg, ObjectClass, sample_object_class)
CORNFUSION_CASE(corn_msgs::msg, Instance2D, sample_instance)
CORNFUSION_CASE(corn_msgs::msg, InstanceArray, sample_instance_array)
CORNFUSION_CASE(corn_msgs::msg, ObjectPoints, sample_object_points)
CORNFUSION_CASE(corn_msgs::msg, ObjectPointsArray, sample_object_points_array)
CORNFUSION_CASE(corn_msgs::msg, SensorMotion, sample_sensor_motion)
CORNFUSION_CASE(corn_msgs::msg, ObjectWeight, [](int seed) {
  corn_msgs::msg::ObjectWeight w;
  w.instance_id(static_cast<uint32_t>(seed));
  w.lidar_weight(0.125 * seed);
  w.depth_weight(1.0 - 0.125 * seed);
  w.fusion_case(corn_msgs::msg::ObjectWeight_Constants::CASE_LIDAR_ONLY);
  return w;
})
CORNFUSION_CASE(corn_msgs::msg, MotionEstimate, sample_motion_estimate)
CORNFUSION_CASE(corn_msgs::msg, Stalk, [](int seed) {
  corn_msgs::msg::Stalk m;
  m.id(static_cast<uint32_t>(256 * seed));
  m.fragment_ids({static_cast<uint32_t>(256 * seed), static_cast<uint32_t>(256 * seed + 1)});
  m.diameter_m(0.025);
  m.height_min_m(0.05);
  m.height_max_m(0.6);
  m.num_points(1234);
  m.num_segments(2);
  return m;
})
CORNFUSION_CASE(corn_msgs::msg, StalkArray, [](int seed) {
  corn_msgs::msg::StalkArray m;
  m.method("fill_dbscan");
  m.instance_ids_in({static_cast<uint32_t>(seed), 7u});
  corn_msgs::msg::Stalk st;
  st.id(static_cast<uint32_t>(seed));
  m.stalks().push_back(st);
  return m;
})
CORNFUSION_CASE(corn_msgs::msg, StalkTrack, [](int seed) {
  corn_msgs::msg::StalkTrack m;
  m.track_id(static_cast<uint32_t>(seed + 1));
  m.stalk_id(512);
  m.fragment_ids({512u, 513u});
  m.diameter_m(0.021);
  m.observations(9);
  m.frames_since_seen(0);
  m.confirmed(true);
  return m;
})
CORNFUSION_CASE(corn_msgs::msg, StalkTracks, [](int seed) {
  corn_msgs::msg::StalkTracks m;
  m.odom_frame("odom");
  m.odometry_status(1);
  corn_msgs::msg::StalkTrack t;
  t.track_id(static_cast<uint32_t>(seed));
  m.tracks().push_back(t);
  return m;
})
CORNFUSION_CASE(corn_msgs::msg, RowLine, [](int seed) {
  corn_msgs::msg::RowLine m;
  m.valid(true);
  m.offset_m(0.3 + seed);
  m.rms_m(0.01);
  m.num_stalks(8);
  m.num_outliers(1);
  return m;
})
CORNFUSION_CASE(corn_msgs::msg, RowLines, [](int seed) {
  corn_msgs::msg::RowLines m;
  m.valid(true);
  m.lateral_offset_m(0.01 * seed);
  m.heading_rad(0.02);
  m.heading_error_rad(-0.02);
  m.quality(0.8);
  m.num_stalks(16);
  return m;
})
CORNFUSION_CASE(corn_msgs::msg, HullFeatures, sample_hull)
CORNFUSION_CASE(corn_msgs::msg, CornFeature, sample_corn_feature)
CORNFUSION_CASE(corn_msgs::msg, CornFeatures, sample_corn_features)
CORNFUSION_CASE(corn_msgs::msg, DiagnosticCounter, [](int seed) {
  corn_msgs::msg::DiagnosticCounter c;
  c.name("n" + std::to_string(seed));
  c.value(static_cast<uint64_t>(seed) + 5);
  return c;
})
CORNFUSION_CASE(corn_msgs::msg, StageDiagnostics, sample_stage_diagnostics)
CORNFUSION_CASE(corn_msgs::msg, GroundTruthObject, sample_truth_object)
CORNFUSION_CASE(corn_msgs::msg, GroundTruth, sample_ground_truth)
#undef CORNFUSION_CASE

std::string slash_name(const char* ns_colon_type) {
  std::string s(ns_colon_type);
  for (std::size_t p; (p = s.find("::")) != std::string::npos;) s.replace(p, 2, "/");
  std::string out;
  for (char c : s) {
    if (c != ' ') out += c;
  }
  return out;
}

template <typename C>
class MessageTypeTest : public ::testing::Test {};

using AllTypes = ::testing::Types<
    Case<builtin_interfaces::msg::Time, builtin_interfaces::msg::TimePubSubType>,
    Case<std_msgs::msg::Header, std_msgs::msg::HeaderPubSubType>,
    Case<rosgraph_msgs::msg::Clock, rosgraph_msgs::msg::ClockPubSubType>,
    Case<geometry_msgs::msg::Point, geometry_msgs::msg::PointPubSubType>,
    Case<geometry_msgs::msg::Point32, geometry_msgs::msg::Point32PubSubType>,
    Case<geometry_msgs::msg::Vector3, geometry_msgs::msg::Vector3PubSubType>,
    Case<geometry_msgs::msg::Quaternion, geometry_msgs::msg::QuaternionPubSubType>,
    Case<geometry_msgs::msg::Pose, geometry_msgs::msg::PosePubSubType>,
    Case<geometry_msgs::msg::Transform, geometry_msgs::msg::TransformPubSubType>,
    Case<geometry_msgs::msg::TransformStamped, geometry_msgs::msg::TransformStampedPubSubType>,
    Case<geometry_msgs::msg::Polygon, geometry_msgs::msg::PolygonPubSubType>,
    Case<tf2_msgs::msg::TFMessage, tf2_msgs::msg::TFMessagePubSubType>,
    Case<sensor_msgs::msg::PointField, sensor_msgs::msg::PointFieldPubSubType>,
    Case<sensor_msgs::msg::PointCloud2, sensor_msgs::msg::PointCloud2PubSubType>,
    Case<sensor_msgs::msg::Image, sensor_msgs::msg::ImagePubSubType>,
    Case<sensor_msgs::msg::RegionOfInterest, sensor_msgs::msg::RegionOfInterestPubSubType>,
    Case<sensor_msgs::msg::CameraInfo, sensor_msgs::msg::CameraInfoPubSubType>,
    Case<sensor_msgs::msg::Imu, sensor_msgs::msg::ImuPubSubType>,
    Case<corn_msgs::msg::ObjectClass, corn_msgs::msg::ObjectClassPubSubType>,
    Case<corn_msgs::msg::Instance2D, corn_msgs::msg::Instance2DPubSubType>,
    Case<corn_msgs::msg::InstanceArray, corn_msgs::msg::InstanceArrayPubSubType>,
    Case<corn_msgs::msg::ObjectPoints, corn_msgs::msg::ObjectPointsPubSubType>,
    Case<corn_msgs::msg::ObjectPointsArray, corn_msgs::msg::ObjectPointsArrayPubSubType>,
    Case<corn_msgs::msg::SensorMotion, corn_msgs::msg::SensorMotionPubSubType>,
    Case<corn_msgs::msg::ObjectWeight, corn_msgs::msg::ObjectWeightPubSubType>,
    Case<corn_msgs::msg::MotionEstimate, corn_msgs::msg::MotionEstimatePubSubType>,
    Case<corn_msgs::msg::Stalk, corn_msgs::msg::StalkPubSubType>,
    Case<corn_msgs::msg::StalkArray, corn_msgs::msg::StalkArrayPubSubType>,
    Case<corn_msgs::msg::StalkTrack, corn_msgs::msg::StalkTrackPubSubType>,
    Case<corn_msgs::msg::StalkTracks, corn_msgs::msg::StalkTracksPubSubType>,
    Case<corn_msgs::msg::RowLine, corn_msgs::msg::RowLinePubSubType>,
    Case<corn_msgs::msg::RowLines, corn_msgs::msg::RowLinesPubSubType>,
    Case<corn_msgs::msg::HullFeatures, corn_msgs::msg::HullFeaturesPubSubType>,
    Case<corn_msgs::msg::CornFeature, corn_msgs::msg::CornFeaturePubSubType>,
    Case<corn_msgs::msg::CornFeatures, corn_msgs::msg::CornFeaturesPubSubType>,
    Case<corn_msgs::msg::DiagnosticCounter, corn_msgs::msg::DiagnosticCounterPubSubType>,
    Case<corn_msgs::msg::StageDiagnostics, corn_msgs::msg::StageDiagnosticsPubSubType>,
    Case<corn_msgs::msg::GroundTruthObject, corn_msgs::msg::GroundTruthObjectPubSubType>,
    Case<corn_msgs::msg::GroundTruth, corn_msgs::msg::GroundTruthPubSubType>>;

class TypeNames {
 public:
  template <typename T>
  static std::string GetName(int) {
    return slash_name(ros_type<typename T::MsgT>());
  }
};
TYPED_TEST_SUITE(MessageTypeTest, AllTypes, TypeNames);

TYPED_TEST(MessageTypeTest, RoundTripsThroughCdr) {
  using Msg = typename TypeParam::MsgT;
  typename TypeParam::PubSubT type;
  Msg original = sample<Msg>(3);
  SerializedPayload_t payload(type.getSerializedSizeProvider(&original)());
  ASSERT_TRUE(type.serialize(&original, &payload));
  ASSERT_GE(payload.length, 4u);
  // Encapsulation header: CDR little-endian (XCDR1), options 0 — what ROS 2 readers expect.
  EXPECT_EQ(payload.data[0], 0x00);
  EXPECT_EQ(payload.data[1], 0x01);
  EXPECT_EQ(payload.data[2], 0x00);
  EXPECT_EQ(payload.data[3], 0x00);
  Msg decoded;
  ASSERT_TRUE(type.deserialize(&payload, &decoded));
  EXPECT_TRUE(decoded == original);
  EXPECT_FALSE(decoded == sample<Msg>(4)) << "samples must differ per seed, or the round trip proves nothing";
}

TYPED_TEST(MessageTypeTest, DdsTypeNameFollowsRos2Mapping) {
  typename TypeParam::PubSubT type;
  const std::string ros = slash_name(ros_type<typename TypeParam::MsgT>());
  EXPECT_EQ(std::string(type.getName()), common::dds_type_name(ros));
  EXPECT_EQ(common::ros_type_name(type.getName()).value_or(""), ros);
  EXPECT_FALSE(type.m_isGetKeyDefined) << "ROS 2 types are unkeyed";
}

TEST(WireFormat, TimeIsTwoLittleEndianWords) {
  builtin_interfaces::msg::TimePubSubType type;
  builtin_interfaces::msg::Time t;
  t.sec(1);
  t.nanosec(0x01020304u);
  SerializedPayload_t payload(64);
  ASSERT_TRUE(type.serialize(&t, &payload));
  const std::vector<uint8_t> bytes(payload.data, payload.data + payload.length);
  const std::vector<uint8_t> expected = {0, 1, 0, 0, 1, 0, 0, 0, 4, 3, 2, 1};
  EXPECT_EQ(bytes, expected);
}

TEST(WireFormat, HeaderStringCarriesLengthWithTerminator) {
  std_msgs::msg::HeaderPubSubType type;
  std_msgs::msg::Header h;
  h.stamp(builtin_interfaces::msg::Time());
  h.frame_id("map");
  SerializedPayload_t payload(64);
  ASSERT_TRUE(type.serialize(&h, &payload));
  const std::vector<uint8_t> bytes(payload.data, payload.data + payload.length);
  // encapsulation, sec, nanosec, length 4 ("map\0"), characters
  const std::vector<uint8_t> expected = {0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 4, 0, 0, 0, 'm', 'a', 'p', 0};
  EXPECT_EQ(bytes, expected);
}

TEST(WireFormat, PointCloud2DataIsAByteSequenceAfterAlignedSteps) {
  // Field order as in sensor_msgs/msg/PointCloud2.msg, CDR alignment rules included.
  sensor_msgs::msg::PointCloud2PubSubType type;
  sensor_msgs::msg::PointCloud2 c;
  c.header().frame_id("");  // 1-byte string (just the terminator)
  c.height(1);
  c.width(2);
  c.is_bigendian(false);
  c.point_step(1);
  c.row_step(2);
  c.data({0xAB, 0xCD});
  c.is_dense(true);
  SerializedPayload_t payload(128);
  ASSERT_TRUE(type.serialize(&c, &payload));
  const std::vector<uint8_t> bytes(payload.data, payload.data + payload.length);
  const std::vector<uint8_t> expected = {
      0, 1, 0, 0,                 // encapsulation
      0, 0, 0, 0, 0, 0, 0, 0,     // stamp
      1, 0, 0, 0, 0, 0, 0, 0,     // frame_id "" (length 1, '\0', 3 padding)
      1, 0, 0, 0, 2, 0, 0, 0,     // height, width
      0, 0, 0, 0,                 // fields: empty sequence
      0, 0, 0, 0,                 // is_bigendian + padding
      1, 0, 0, 0, 2, 0, 0, 0,     // point_step, row_step
      2, 0, 0, 0, 0xAB, 0xCD,     // data
      1};                         // is_dense
  EXPECT_EQ(bytes, expected);
}

TEST(RosNames, TopicsMapToRtPrefix) {
  EXPECT_EQ(common::dds_topic_name("/lidar/points"), "rt/lidar/points");
  EXPECT_EQ(common::dds_topic_name("/camera/aligned_depth_to_color/image_raw"),
            "rt/camera/aligned_depth_to_color/image_raw");
  EXPECT_EQ(common::ros_topic_name("rt/tf_static").value_or(""), "/tf_static");
  EXPECT_FALSE(common::ros_topic_name("rq/service/request").has_value());
  for (const char* bad : {"", "/", "lidar/points", "/lidar//points", "/lidar/", "/1lidar", "/li-dar"}) {
    EXPECT_FALSE(common::is_valid_ros_topic(bad)) << bad;
    EXPECT_THROW(common::dds_topic_name(bad), std::invalid_argument) << bad;
  }
}

TEST(RosNames, TypesMapToDdsUnderscore) {
  EXPECT_EQ(common::dds_type_name("sensor_msgs/msg/PointCloud2"), "sensor_msgs::msg::dds_::PointCloud2_");
  EXPECT_EQ(common::ros_type_name("corn_msgs::msg::dds_::CornFeatures_").value_or(""), "corn_msgs/msg/CornFeatures");
  EXPECT_FALSE(common::ros_type_name("sensor_msgs::msg::PointCloud2").has_value());
  EXPECT_THROW(common::dds_type_name("sensor_msgs/PointCloud2"), std::invalid_argument);
  EXPECT_THROW(common::dds_type_name("a/b/c/d"), std::invalid_argument);
}

}  // namespace
}  // namespace cornfusion::test
