// Cross-vendor interop: our Fast DDS writer -> a Cyclone DDS reader (idlc types from the same idl/).
//
// Both participants live in this process and talk RTPS over UDP on 127.0.0.1 only (domain 41):
// Fast DDS with one UDPv4 transport whitelisted to 127.0.0.1, no SHM, unicast discovery to the
// initial peer 127.0.0.1; Cyclone with NetworkInterface 127.0.0.1, AllowMulticast false and the
// peer 127.0.0.1 (cyclone_reader.cpp). Every field of what Cyclone delivers is compared with
// what Fast DDS wrote. This is how an rmw_cyclonedds ROS 2 node would see our topics.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "cornfusion/common/point_cloud2.hpp"
#include "cyclone_reader.hpp"
#include "sensor_msgs/msg/ImagePubSubTypes.h"
#include "sensor_msgs/msg/ImuPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace {

using namespace std::chrono_literals;
namespace cy = cornfusion::interop::cyclone;
namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

constexpr uint32_t kDomain = 41;  // this test's own domain (other tests use other ids)
constexpr std::chrono::milliseconds kMatchTimeout = 10s;  // each wait; all of them stay under ctest's 60 s
constexpr std::chrono::milliseconds kDataTimeout = 10s;

// ---- Fast DDS side -----------------------------------------------------------------------------

/// 127.0.0.1 with port 0: Fast DDS fills in the well-known port of the role it is used for.
Locator_t loopback_locator() {
  Locator_t loc;
  loc.kind = LOCATOR_KIND_UDPv4;
  IPLocator::setIPv4(loc, 127, 0, 0, 1);
  loc.port = 0;
  return loc;
}

/// A Fast DDS participant that uses 127.0.0.1 only: one UDPv4 transport whitelisted to it (no
/// built-in transports, so no SHM, which Cyclone cannot read), unicast metatraffic and user
/// locators on it, no multicast locators, and discovery through the initial peer 127.0.0.1.
class FastDdsParticipant {
 public:
  explicit FastDdsParticipant(uint32_t domain_id) {
    fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
    qos.name("cornfusion_interop_cyclone_writer");
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList = {"127.0.0.1"};
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports = {udp};

    auto& wire = qos.wire_protocol();
    wire.builtin.initialPeersList.clear();
    wire.builtin.initialPeersList.push_back(loopback_locator());
    wire.builtin.metatrafficUnicastLocatorList.clear();
    wire.builtin.metatrafficUnicastLocatorList.push_back(loopback_locator());
    wire.builtin.metatrafficMulticastLocatorList.clear();
    wire.builtin.avoid_builtin_multicast = true;
    wire.default_unicast_locator_list.clear();
    wire.default_unicast_locator_list.push_back(loopback_locator());
    wire.default_multicast_locator_list.clear();

    participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(domain_id, qos);
    if (participant_ == nullptr) {
      throw std::runtime_error("Fast DDS: create_participant failed");
    }
  }

  ~FastDdsParticipant() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  FastDdsParticipant(const FastDdsParticipant&) = delete;
  FastDdsParticipant& operator=(const FastDdsParticipant&) = delete;

  fdds::DomainParticipant* get() const noexcept { return participant_; }

 private:
  fdds::DomainParticipant* participant_ = nullptr;
};

/// Counts matched readers and lets a test wait for them (listener + condition variable).
class MatchListener : public fdds::DataWriterListener {
 public:
  void on_publication_matched(fdds::DataWriter* /*writer*/, const fdds::PublicationMatchedStatus& info) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      current_ = info.current_count;
    }
    cv_.notify_all();
  }

  bool wait_for(int32_t count, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return current_ >= count; });
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  int32_t current_ = 0;
};

/// A reliable, keep-last 8, volatile Fast DDS writer of one topic.
class FastDdsWriter {
 public:
  FastDdsWriter(FastDdsParticipant& participant, fdds::TopicDataType* type, const std::string& topic)
      : participant_(participant.get()), type_(type) {
    if (type_.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("Fast DDS: register_type failed");
    }
    topic_ = participant_->create_topic(topic, type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    if (topic_ == nullptr || publisher_ == nullptr) {
      throw std::runtime_error("Fast DDS: create_topic/create_publisher failed for " + topic);
    }
    fdds::DataWriterQos wqos = publisher_->get_default_datawriter_qos();
    wqos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    wqos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    wqos.history().depth = 8;
    wqos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    wqos.data_sharing().off();
    // Heartbeat every 100 ms instead of 3 s: a single unfragmented sample carries no heartbeat, so
    // with the default the Cyclone reader's ACKNACK (wait_for_acknowledgments) would take ~3 s.
    wqos.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 100000000);
    writer_ = publisher_->create_datawriter(topic_, wqos, &listener_, fdds::StatusMask::publication_matched());
    if (writer_ == nullptr) {
      throw std::runtime_error("Fast DDS: create_datawriter failed for " + topic);
    }
  }

  ~FastDdsWriter() {
    publisher_->delete_datawriter(writer_);
    participant_->delete_publisher(publisher_);
    participant_->delete_topic(topic_);
  }

  FastDdsWriter(const FastDdsWriter&) = delete;
  FastDdsWriter& operator=(const FastDdsWriter&) = delete;

  std::string type_name() const { return type_.get_type_name(); }
  bool wait_for_readers(int32_t count, std::chrono::milliseconds timeout) { return listener_.wait_for(count, timeout); }
  bool write(void* sample) { return writer_->write(sample); }
  bool wait_for_acknowledgments(std::chrono::seconds timeout) {
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(static_cast<int32_t>(timeout.count()), 0)) ==
           ReturnCode_t::RETCODE_OK;
  }

 private:
  fdds::DomainParticipant* participant_;
  fdds::TypeSupport type_;
  MatchListener listener_;
  fdds::Topic* topic_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
};

// ---- test data ---------------------------------------------------------------------------------

std_msgs::msg::Header make_header(int32_t sec, uint32_t nanosec, const std::string& frame_id) {
  std_msgs::msg::Header h;
  h.stamp().sec(sec);
  h.stamp().nanosec(nanosec);
  h.frame_id(frame_id);
  return h;
}

/// A LiDAR-like cloud: x, y, z, intensity (float32), ring (uint16), time (float32); 5000 points of
/// 22 bytes (110 kB, so Fast DDS must fragment it over UDP), one NaN point, so is_dense is false.
sensor_msgs::msg::PointCloud2 make_cloud() {
  using namespace sensor_msgs::msg::PointField_Constants;
  constexpr std::size_t kPoints = 5000;
  sensor_msgs::msg::PointCloud2 msg = cornfusion::common::make_point_cloud2(
      make_header(1700000123, 456789012, "lidar_link"),
      {{"x", FLOAT32, 1}, {"y", FLOAT32, 1}, {"z", FLOAT32, 1}, {"intensity", FLOAT32, 1}, {"ring", UINT16, 1},
       {"time", FLOAT32, 1}},
      kPoints);
  cornfusion::common::PointCloud2Writer w(msg);
  const auto& intensity = w.field("intensity");
  const auto& ring = w.field("ring");
  const auto& time = w.field("time");
  for (std::size_t i = 0; i < kPoints; ++i) {
    const double a = 0.0012566 * static_cast<double>(i);
    const double r = 2.0 + 0.001 * static_cast<double>(i % 977);
    w.set_xyz(i, Eigen::Vector3f(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)),
                                 static_cast<float>(-0.5 + 0.03 * static_cast<double>(i % 32))));
    w.set(intensity, i, static_cast<double>((i * 37) % 256));
    w.set(ring, i, static_cast<double>(i % 32));
    w.set(time, i, 1e-5 * static_cast<double>(i));
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  w.set_xyz(1234, Eigen::Vector3f(nan, nan, nan));
  msg.is_dense(false);
  return msg;
}

/// A 64x48 rgb8 image with a per-pixel pattern.
sensor_msgs::msg::Image make_image() {
  sensor_msgs::msg::Image msg;
  msg.header(make_header(1700000124, 999999999, "camera_color_optical_frame"));
  msg.height(48);
  msg.width(64);
  msg.encoding("rgb8");
  msg.is_bigendian(0);
  msg.step(64 * 3);
  std::vector<uint8_t> data(static_cast<std::size_t>(msg.step()) * msg.height());
  for (std::size_t i = 0; i < data.size(); ++i) {
    data[i] = static_cast<uint8_t>((i * 131 + i / 192 * 7) % 251);
  }
  msg.data(std::move(data));
  return msg;
}

/// An Imu with every value distinct, covariances included.
sensor_msgs::msg::Imu make_imu() {
  sensor_msgs::msg::Imu msg;
  msg.header(make_header(1700000125, 1, "imu_link"));
  msg.orientation().x(0.0106);
  msg.orientation().y(-0.0212);
  msg.orientation().z(0.7068);
  msg.orientation().w(0.7070);
  msg.angular_velocity().x(0.011);
  msg.angular_velocity().y(-0.022);
  msg.angular_velocity().z(0.033);
  msg.linear_acceleration().x(0.12);
  msg.linear_acceleration().y(-0.34);
  msg.linear_acceleration().z(9.81);
  for (std::size_t i = 0; i < 9; ++i) {
    const double k = static_cast<double>(i + 1);
    msg.orientation_covariance()[i] = 1e-4 * k;
    msg.angular_velocity_covariance()[i] = 2e-5 * k + 1e-7;
    msg.linear_acceleration_covariance()[i] = 3e-3 * k - 5e-6;
  }
  return msg;
}

// ---- comparison --------------------------------------------------------------------------------

::testing::AssertionResult same_bytes(const std::vector<uint8_t>& sent, const std::vector<uint8_t>& got) {
  if (sent.size() != got.size()) {
    return ::testing::AssertionFailure() << "sizes differ: sent " << sent.size() << ", got " << got.size();
  }
  for (std::size_t i = 0; i < sent.size(); ++i) {
    if (sent[i] != got[i]) {
      return ::testing::AssertionFailure() << "first difference at byte " << i << ": sent " << int{sent[i]}
                                           << ", got " << int{got[i]};
    }
  }
  return ::testing::AssertionSuccess();
}

void expect_header_eq(const std_msgs::msg::Header& sent, const cy::HeaderData& got) {
  EXPECT_EQ(got.stamp.sec, sent.stamp().sec());
  EXPECT_EQ(got.stamp.nanosec, sent.stamp().nanosec());
  EXPECT_EQ(got.frame_id, sent.frame_id());
}

void expect_eq(const sensor_msgs::msg::PointCloud2& sent, const cy::PointCloud2Data& got) {
  expect_header_eq(sent.header(), got.header);
  EXPECT_EQ(got.height, sent.height());
  EXPECT_EQ(got.width, sent.width());
  ASSERT_EQ(got.fields.size(), sent.fields().size());
  for (std::size_t i = 0; i < sent.fields().size(); ++i) {
    SCOPED_TRACE("field " + sent.fields()[i].name());
    EXPECT_EQ(got.fields[i].name, sent.fields()[i].name());
    EXPECT_EQ(got.fields[i].offset, sent.fields()[i].offset());
    EXPECT_EQ(got.fields[i].datatype, sent.fields()[i].datatype());
    EXPECT_EQ(got.fields[i].count, sent.fields()[i].count());
  }
  EXPECT_EQ(got.is_bigendian, sent.is_bigendian());
  EXPECT_EQ(got.point_step, sent.point_step());
  EXPECT_EQ(got.row_step, sent.row_step());
  EXPECT_TRUE(same_bytes(sent.data(), got.data));
  EXPECT_EQ(got.is_dense, sent.is_dense());
}

void expect_eq(const sensor_msgs::msg::Image& sent, const cy::ImageData& got) {
  expect_header_eq(sent.header(), got.header);
  EXPECT_EQ(got.height, sent.height());
  EXPECT_EQ(got.width, sent.width());
  EXPECT_EQ(got.encoding, sent.encoding());
  EXPECT_EQ(got.is_bigendian, sent.is_bigendian());
  EXPECT_EQ(got.step, sent.step());
  EXPECT_TRUE(same_bytes(sent.data(), got.data));
}

void expect_vec3_eq(const geometry_msgs::msg::Vector3& sent, const cy::Vector3Data& got) {
  EXPECT_EQ(got.x, sent.x());
  EXPECT_EQ(got.y, sent.y());
  EXPECT_EQ(got.z, sent.z());
}

void expect_eq(const sensor_msgs::msg::Imu& sent, const cy::ImuData& got) {
  expect_header_eq(sent.header(), got.header);
  EXPECT_EQ(got.orientation.x, sent.orientation().x());
  EXPECT_EQ(got.orientation.y, sent.orientation().y());
  EXPECT_EQ(got.orientation.z, sent.orientation().z());
  EXPECT_EQ(got.orientation.w, sent.orientation().w());
  EXPECT_EQ(got.orientation_covariance, sent.orientation_covariance());
  expect_vec3_eq(sent.angular_velocity(), got.angular_velocity);
  EXPECT_EQ(got.angular_velocity_covariance, sent.angular_velocity_covariance());
  expect_vec3_eq(sent.linear_acceleration(), got.linear_acceleration);
  EXPECT_EQ(got.linear_acceleration_covariance, sent.linear_acceleration_covariance());
}

// ---- the network stays on loopback -------------------------------------------------------------

/// The inodes of the sockets this process holds (from /proc/self/fd).
std::set<std::string> own_socket_inodes() {
  std::set<std::string> inodes;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd")) {
    std::error_code ec;
    const std::string target = std::filesystem::read_symlink(entry.path(), ec).string();
    if (!ec && target.rfind("socket:[", 0) == 0) {
      inodes.insert(target.substr(8, target.size() - 9));
    }
  }
  return inodes;
}

/// Every UDP socket of this process is bound to 127.0.0.1 (Fast DDS: all; Cyclone: transmit) or
/// to the wildcard (Cyclone binds its unicast receive sockets to ANY, as it always does); none to
/// another address, and none is IPv6. Returns the local addresses seen, for the failure message.
::testing::AssertionResult udp_sockets_loopback_only() {
  const std::set<std::string> mine = own_socket_inodes();
  std::ostringstream seen;
  bool ok = true;
  std::size_t count = 0;
  struct Table {
    const char* path;
    const char* label;
    bool ipv6;
  };
  for (const Table& table : {Table{"/proc/self/net/udp", "udp", false}, Table{"/proc/self/net/udp6", "udp6", true}}) {
    std::ifstream in(table.path);
    std::string line;
    std::getline(in, line);  // column titles
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string sl, local, remote, st, queues, timer, retr, uid, timeout, inode;
      fields >> sl >> local >> remote >> st >> queues >> timer >> retr >> uid >> timeout >> inode;
      if (mine.count(inode) == 0) {
        continue;
      }
      ++count;
      seen << ' ' << table.label << ':' << local;
      // /proc prints the IPv4 address as a host-order hex word: 0100007F is 127.0.0.1 here.
      const std::string addr = local.substr(0, local.find(':'));
      if (table.ipv6 || (addr != "0100007F" && addr != "00000000")) {
        ok = false;
      }
    }
  }
  if (count == 0) {
    return ::testing::AssertionFailure() << "no UDP socket of this process found";
  }
  if (!ok) {
    return ::testing::AssertionFailure() << "a UDP socket is bound off loopback:" << seen.str();
  }
  return ::testing::AssertionSuccess() << count << " UDP sockets:" << seen.str();
}

// ---- the tests ---------------------------------------------------------------------------------

/// Waits until each side sees the other and checks what Cyclone learnt about the writer.
/// (The tests create Fast DDS first: it takes the first well-known port pair on 127.0.0.1 and
/// Cyclone's automatic participant index moves on to the next.)
void expect_matched(FastDdsWriter& writer, cy::CycloneReader& reader, const std::string& topic) {
  ASSERT_TRUE(writer.wait_for_readers(1, kMatchTimeout))
      << "Fast DDS writer on " << topic << " saw no Cyclone reader within " << kMatchTimeout.count() << " ms";
  ASSERT_TRUE(reader.wait_for_writers(1, kMatchTimeout))
      << "Cyclone reader on " << topic << " saw no Fast DDS writer within " << kMatchTimeout.count() << " ms";
  bool found = false;
  for (const cy::MatchedWriter& w : reader.matched_writers()) {
    EXPECT_EQ(w.topic_name, topic);
    EXPECT_EQ(w.type_name, writer.type_name());
    found = found || (w.topic_name == topic && w.type_name == writer.type_name());
  }
  EXPECT_TRUE(found) << "Cyclone's discovery data shows no writer of " << writer.type_name() << " on " << topic;
}

constexpr char kProbeFrame[] = "probe";

/// The reliable session handshake. Cyclone 0.10 reports SUBSCRIPTION_MATCHED a moment before its
/// proxy writer delivers to the new reader: a volatile sample that arrives in that window is
/// dropped ("no readers" in Cyclone's trace) and acknowledged all the same, so it is lost for good
/// (here: in a few percent of runs). A ROS 2 node on rmw_cyclonedds can miss a first message
/// right after discovery the same way. So before the samples under test, probe samples (frame_id
/// "probe") are written until one arrives, each wait a bounded wait on Cyclone's read condition;
/// from then on every sample must arrive.
template <class Msg, class Take>
::testing::AssertionResult sync_with_probe(FastDdsWriter& writer, Msg probe, Take take) {
  probe.header().frame_id(kProbeFrame);
  const auto deadline = std::chrono::steady_clock::now() + kMatchTimeout;
  int sent = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (!writer.write(&probe)) {
      return ::testing::AssertionFailure() << "Fast DDS write of probe " << sent << " failed";
    }
    ++sent;
    if (take(100ms).has_value()) {
      return ::testing::AssertionSuccess() << "a probe arrived after " << sent << " written";
    }
  }
  return ::testing::AssertionFailure() << "no probe arrived within " << kMatchTimeout.count() << " ms (" << sent
                                       << " written)";
}

/// The next sample that is not a probe (late probes are skipped: they precede it, in order).
template <class Take>
auto take_sample(Take take) -> decltype(take(kDataTimeout)) {
  const auto deadline = std::chrono::steady_clock::now() + kDataTimeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    auto got = take(std::max(left, std::chrono::milliseconds(0)));
    if (!got.has_value() || got->header.frame_id != kProbeFrame) {
      return got;
    }
  }
}

TEST(CycloneInterop, TypeNamesMapToRos2) {
  // idlc names the types after the IDL modules; ROS 2 (and our fastddsgen -typeros2) put them in dds_.
  EXPECT_EQ(cy::idlc_type_name(cy::CycloneType::kPointCloud2), "sensor_msgs::msg::PointCloud2");
  EXPECT_EQ(cy::ros_dds_type_name(cy::CycloneType::kPointCloud2),
            sensor_msgs::msg::PointCloud2PubSubType().getName());
  EXPECT_EQ(cy::ros_dds_type_name(cy::CycloneType::kImage), sensor_msgs::msg::ImagePubSubType().getName());
  EXPECT_EQ(cy::ros_dds_type_name(cy::CycloneType::kImu), sensor_msgs::msg::ImuPubSubType().getName());
  EXPECT_EQ(cy::ros_dds_type_name(cy::CycloneType::kImu), "sensor_msgs::msg::dds_::Imu_");
}

TEST(CycloneInterop, PointCloud2FromFastDdsArrivesIntact) {
  const std::string topic = "rt/lidar/points";
  FastDdsParticipant fast(kDomain);
  cy::CycloneParticipant cyclone(kDomain);
  FastDdsWriter writer(fast, new sensor_msgs::msg::PointCloud2PubSubType(), topic);
  cy::CycloneReader reader(cyclone, cy::CycloneType::kPointCloud2, topic);
  const auto take = [&reader](std::chrono::milliseconds t) { return reader.take_point_cloud2(t); };
  expect_matched(writer, reader, topic);
  if (HasFatalFailure()) {
    return;
  }
  ASSERT_TRUE(sync_with_probe(writer, sensor_msgs::msg::PointCloud2(), take));

  sensor_msgs::msg::PointCloud2 sent = make_cloud();
  ASSERT_GT(sent.data().size(), 65536U) << "the cloud must need fragmentation";
  ASSERT_TRUE(writer.write(&sent));
  const std::optional<cy::PointCloud2Data> got = take_sample(take);
  ASSERT_TRUE(got.has_value()) << "Cyclone received no PointCloud2 on " << topic << " within "
                               << kDataTimeout.count() << " ms";
  expect_eq(sent, *got);
  EXPECT_TRUE(writer.wait_for_acknowledgments(5s)) << "the Cyclone reader did not acknowledge the sample";
  EXPECT_TRUE(udp_sockets_loopback_only());
}

TEST(CycloneInterop, ImageFromFastDdsArrivesIntact) {
  const std::string topic = "rt/camera/color/image_raw";
  FastDdsParticipant fast(kDomain);
  cy::CycloneParticipant cyclone(kDomain);
  FastDdsWriter writer(fast, new sensor_msgs::msg::ImagePubSubType(), topic);
  cy::CycloneReader reader(cyclone, cy::CycloneType::kImage, topic);
  const auto take = [&reader](std::chrono::milliseconds t) { return reader.take_image(t); };
  expect_matched(writer, reader, topic);
  if (HasFatalFailure()) {
    return;
  }
  ASSERT_TRUE(sync_with_probe(writer, sensor_msgs::msg::Image(), take));

  sensor_msgs::msg::Image sent = make_image();
  ASSERT_TRUE(writer.write(&sent));
  const std::optional<cy::ImageData> got = take_sample(take);
  ASSERT_TRUE(got.has_value()) << "Cyclone received no Image on " << topic << " within " << kDataTimeout.count()
                               << " ms";
  expect_eq(sent, *got);
  EXPECT_TRUE(writer.wait_for_acknowledgments(5s)) << "the Cyclone reader did not acknowledge the sample";
  EXPECT_TRUE(udp_sockets_loopback_only());
}

TEST(CycloneInterop, ImuFromFastDdsArrivesIntact) {
  const std::string topic = "rt/imu/data";
  FastDdsParticipant fast(kDomain);
  cy::CycloneParticipant cyclone(kDomain);
  FastDdsWriter writer(fast, new sensor_msgs::msg::ImuPubSubType(), topic);
  cy::CycloneReader reader(cyclone, cy::CycloneType::kImu, topic);
  const auto take = [&reader](std::chrono::milliseconds t) { return reader.take_imu(t); };
  expect_matched(writer, reader, topic);
  if (HasFatalFailure()) {
    return;
  }
  ASSERT_TRUE(sync_with_probe(writer, sensor_msgs::msg::Imu(), take));

  // Several samples in a row: all arrive, in order, each intact.
  std::vector<sensor_msgs::msg::Imu> sent;
  for (int i = 0; i < 3; ++i) {
    sent.push_back(make_imu());
    sent.back().header().stamp().nanosec(static_cast<uint32_t>(1 + i * 2500000));
    sent.back().angular_velocity().z(0.033 + 0.001 * i);
  }
  for (auto& m : sent) {
    ASSERT_TRUE(writer.write(&m));
  }
  for (const auto& m : sent) {
    const std::optional<cy::ImuData> got = take_sample(take);
    ASSERT_TRUE(got.has_value()) << "Cyclone received no Imu on " << topic << " within " << kDataTimeout.count()
                                 << " ms";
    expect_eq(m, *got);
  }
  EXPECT_TRUE(writer.wait_for_acknowledgments(5s)) << "the Cyclone reader did not acknowledge the samples";
  EXPECT_TRUE(udp_sockets_loopback_only());
}

}  // namespace
