// A Cyclone DDS reader for sensor_msgs PointCloud2 / Image / Imu, as rmw_cyclonedds would see them.
//
// This header includes neither Cyclone's nor Fast DDS's headers: both vendors' generated headers
// are called "sensor_msgs/msg/PointCloud2.h", so the Cyclone side lives in its own translation
// unit and hands out plain C++ copies of what it received.
//
//   CycloneParticipant p(41);                                     // loopback-only, no multicast
//   CycloneReader r(p, CycloneType::kPointCloud2, "rt/lidar/points");
//   r.wait_for_writers(1, 10s);                                   // subscription matched
//   std::optional<PointCloud2Data> cloud = r.take_point_cloud2(10s);
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace cornfusion::interop::cyclone {

struct TimeData {
  int32_t sec = 0;
  uint32_t nanosec = 0;
};

struct HeaderData {
  TimeData stamp;
  std::string frame_id;
};

struct PointFieldData {
  std::string name;
  uint32_t offset = 0;
  uint8_t datatype = 0;
  uint32_t count = 0;
};

struct PointCloud2Data {
  HeaderData header;
  uint32_t height = 0;
  uint32_t width = 0;
  std::vector<PointFieldData> fields;
  bool is_bigendian = false;
  uint32_t point_step = 0;
  uint32_t row_step = 0;
  std::vector<uint8_t> data;
  bool is_dense = false;
};

struct ImageData {
  HeaderData header;
  uint32_t height = 0;
  uint32_t width = 0;
  std::string encoding;
  uint8_t is_bigendian = 0;
  uint32_t step = 0;
  std::vector<uint8_t> data;
};

struct Vector3Data {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
};

struct QuaternionData {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double w = 0.0;
};

struct ImuData {
  HeaderData header;
  QuaternionData orientation;
  std::array<double, 9> orientation_covariance{};
  Vector3Data angular_velocity;
  std::array<double, 9> angular_velocity_covariance{};
  Vector3Data linear_acceleration;
  std::array<double, 9> linear_acceleration_covariance{};
};

/// The types this reader knows (idlc-generated from idl/, renamed to the ROS 2 DDS type names).
enum class CycloneType { kPointCloud2, kImage, kImu };

/// The DDS type name a reader of `type` registers: the ROS 2 one ("sensor_msgs::msg::dds_::Imu_"),
/// not idlc's ("sensor_msgs::msg::Imu").
std::string ros_dds_type_name(CycloneType type);

/// The idlc descriptor's own type name ("sensor_msgs::msg::Imu"), to show what was replaced.
std::string idlc_type_name(CycloneType type);

/// The Cyclone configuration used: only 127.0.0.1, no multicast, unicast discovery to 127.0.0.1.
std::string loopback_config_xml();

/// A Cyclone domain + participant on `domain_id`, configured by loopback_config_xml().
class CycloneParticipant {
 public:
  /// @throws std::runtime_error naming the failing Cyclone call and its return code.
  explicit CycloneParticipant(uint32_t domain_id);
  ~CycloneParticipant();
  CycloneParticipant(const CycloneParticipant&) = delete;
  CycloneParticipant& operator=(const CycloneParticipant&) = delete;

  int32_t participant() const noexcept { return participant_; }

 private:
  int32_t domain_ = 0;
  int32_t participant_ = 0;
};

/// A writer this reader matched, as Cyclone's discovery data describes it.
struct MatchedWriter {
  std::string topic_name;
  std::string type_name;
};

/// A reliable, keep-all, volatile reader of one topic.
class CycloneReader {
 public:
  /// @throws std::runtime_error if the topic or reader cannot be created.
  CycloneReader(CycloneParticipant& participant, CycloneType type, const std::string& topic);
  ~CycloneReader();
  CycloneReader(const CycloneReader&) = delete;
  CycloneReader& operator=(const CycloneReader&) = delete;

  /// Waits (on a Cyclone waitset, no sleeping) until at least `count` writers are matched.
  /// @return whether they were within `timeout`.
  bool wait_for_writers(int32_t count, std::chrono::milliseconds timeout);

  /// The writers matched now (topic and type name from their discovery data).
  std::vector<MatchedWriter> matched_writers() const;

  /// Takes one valid sample, waiting up to `timeout`; nullopt on timeout.
  /// @throws std::logic_error if the reader is of another type; std::runtime_error on Cyclone errors.
  std::optional<PointCloud2Data> take_point_cloud2(std::chrono::milliseconds timeout);
  std::optional<ImageData> take_image(std::chrono::milliseconds timeout);
  std::optional<ImuData> take_imu(std::chrono::milliseconds timeout);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cornfusion::interop::cyclone
