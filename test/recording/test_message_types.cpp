// The generated message table (runtime/tools/gen_message_types.py -> message_types.hpp): the ROS 2 .msg
// definitions written from idl/, and CDR bytes identical to the Fast DDS type support's.
#include <gtest/gtest.h>

#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "cornfusion/runtime/message_types.hpp"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/ImuPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2.h"

using cornfusion::runtime::find_message_type;
using cornfusion::runtime::message_types;

namespace {

const std::string kRule(80, '=');

/// The MSG: blocks of a definition: name -> text ("" for the type itself).
std::vector<std::pair<std::string, std::string>> blocks(const std::string& def) {
  std::vector<std::pair<std::string, std::string>> out{{"", ""}};
  std::istringstream in(def);
  std::string line;
  while (std::getline(in, line)) {
    if (line == kRule) {
      out.emplace_back();
      continue;
    }
    if (line.rfind("MSG: ", 0) == 0 && out.back().second.empty() && out.size() > 1) {
      out.back().first = line.substr(5);
      continue;
    }
    out.back().second += line + "\n";
  }
  return out;
}

}  // namespace

TEST(MessageTypes, HasEveryTypeOfIdl) {
  for (const char* t : {"sensor_msgs/msg/PointCloud2", "sensor_msgs/msg/Image", "sensor_msgs/msg/CameraInfo",
                        "sensor_msgs/msg/Imu", "tf2_msgs/msg/TFMessage", "rosgraph_msgs/msg/Clock",
                        "corn_msgs/msg/CornFeatures", "corn_msgs/msg/StageDiagnostics", "std_msgs/msg/Header"}) {
    const auto* m = find_message_type(t);
    ASSERT_NE(m, nullptr) << t;
    EXPECT_STREQ(m->info->ros_name, t);
  }
  EXPECT_EQ(find_message_type("std_msgs/msg/String"), nullptr);
}

TEST(MessageTypes, PointCloud2DefinitionIsTheRos2Text) {
  const std::string expected =
      "std_msgs/msg/Header header\nuint32 height\nuint32 width\nsensor_msgs/msg/PointField[] fields\n"
      "bool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n" +
      kRule + "\nMSG: std_msgs/msg/Header\nbuiltin_interfaces/msg/Time stamp\nstring frame_id\n" + kRule +
      "\nMSG: builtin_interfaces/msg/Time\nint32 sec\nuint32 nanosec\n" + kRule +
      "\nMSG: sensor_msgs/msg/PointField\nuint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\nuint8 UINT16=4\n"
      "uint8 INT32=5\nuint8 UINT32=6\nuint8 FLOAT32=7\nuint8 FLOAT64=8\nstring name\nuint32 offset\n"
      "uint8 datatype\nuint32 count\n";
  const auto* pc = find_message_type("sensor_msgs/msg/PointCloud2");
  const auto* ci = find_message_type("sensor_msgs/msg/CameraInfo");
  ASSERT_TRUE(pc != nullptr && ci != nullptr);
  EXPECT_EQ(std::string(pc->definition), expected);
  EXPECT_NE(std::string(ci->definition).find("\nfloat64[9] k\n"), std::string::npos);
}

// Every definition is closed: each complex field type has exactly one MSG: block, and no block is extra.
TEST(MessageTypes, EveryDefinitionContainsExactlyItsDependencies) {
  const std::regex field(R"(^([a-z_0-9]+/msg/[A-Za-z0-9]+)(\[[^\]]*\])? [a-z_0-9]+$)");
  for (const auto& [name, type] : message_types()) {
    const auto b = blocks(type.definition);
    std::set<std::string> defined;
    std::set<std::string> used;
    for (const auto& [block, text] : b) {
      if (!block.empty()) {
        EXPECT_TRUE(defined.insert(block).second) << name << ": " << block << " twice";
      }
      EXPECT_FALSE(text.empty()) << name << ": empty block " << block;
      std::istringstream in(text);
      std::string line;
      std::smatch m;
      while (std::getline(in, line)) {
        if (std::regex_match(line, m, field)) used.insert(m[1]);
      }
    }
    EXPECT_EQ(defined, used) << name;
    EXPECT_EQ(used.count(name), 0u) << name << " uses itself";
  }
}

TEST(MessageTypes, SerializeGivesTheBytesOfTheFastDdsTypeSupport) {
  sensor_msgs::msg::Imu imu;
  imu.header().frame_id("imu_link");
  imu.header().stamp().sec(12);
  imu.header().stamp().nanosec(345);
  imu.orientation().w(0.5);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (double& c : imu.angular_velocity_covariance()) c = u(rng);
  const auto* t = find_message_type("sensor_msgs/msg/Imu");
  std::vector<uint8_t> ours;
  t->serialize(&imu, ours);
  sensor_msgs::msg::ImuPubSubType support;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(support.getSerializedSizeProvider(&imu)());
  ASSERT_TRUE(support.serialize(&imu, &payload));
  ASSERT_EQ(ours.size(), payload.length);
  EXPECT_EQ(std::vector<uint8_t>(payload.data, payload.data + payload.length), ours);
  EXPECT_EQ(ours[0], 0);
  EXPECT_EQ(ours[1], 1);  // CDR_LE
  const auto back = t->deserialize(ours.data(), ours.size());
  EXPECT_TRUE(*std::static_pointer_cast<const sensor_msgs::msg::Imu>(back) == imu);
}

TEST(MessageTypes, DeserializeRejectsBadBytes) {
  const auto* t = find_message_type("sensor_msgs/msg/PointCloud2");
  sensor_msgs::msg::PointCloud2 pc;
  pc.data(std::vector<uint8_t>(100, 7));
  std::vector<uint8_t> b;
  t->serialize(&pc, b);
  EXPECT_THROW(t->deserialize(b.data(), 3), std::runtime_error);  // no encapsulation header
  std::vector<uint8_t> bad = b;
  bad[0] = 7;  // not CDR_BE / CDR_LE
  EXPECT_THROW(t->deserialize(bad.data(), bad.size()), std::runtime_error);
  EXPECT_THROW(t->deserialize(b.data(), b.size() - 50), std::runtime_error);  // cut inside data
  EXPECT_NO_THROW(t->deserialize(b.data(), b.size()));
}
