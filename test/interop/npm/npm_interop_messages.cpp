// Interop with an independent ROS 2 (de)serialiser: @foxglove/rosmsg2-serialization under Node.js.
//
//   npm_interop_messages write <dir>   for each message: <name>.cdr (our PubSubType's full payload,
//                                      encapsulation header included) and <name>.json (the values)
//   npm_interop_messages check <dir>   reads <name>.from_js.cdr (written by rosmsg2_interop.mjs with
//                                      the npm MessageWriter), decodes it with our PubSubType and
//                                      checks every field against the same values
//
// The messages are what our sensor topics carry (DESIGN §3): PointCloud2, Image, CameraInfo, Imu,
// TFMessage. Values are chosen so that a mistake shows: distinct covariances, odd sizes, padded rows.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <nlohmann/json.hpp>

#include "sensor_msgs/msg/CameraInfoPubSubTypes.h"
#include "sensor_msgs/msg/ImagePubSubTypes.h"
#include "sensor_msgs/msg/ImuPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;  // fields in .msg order
using eprosima::fastrtps::rtps::SerializedPayload_t;
using Bytes = std::vector<uint8_t>;

// ---- values as JSON: ROS field names, the shape the npm reader produces ------------------------
// Doubles go out as JSON numbers with round-trip precision (nlohmann writes the shortest exact
// form); float32 values are widened to double exactly, so the JS side compares Math.fround(x) ===.

json finite(double v) {
  if (!std::isfinite(v)) {
    throw std::runtime_error("non-finite value cannot be written as JSON");
  }
  return json(v);
}

template <std::size_t N>
json doubles(const std::array<double, N>& a) {
  json out = json::array();
  for (double v : a) out.push_back(finite(v));
  return out;
}

json doubles(const std::vector<double>& a) {
  json out = json::array();
  for (double v : a) out.push_back(finite(v));
  return out;
}

json bytes(const Bytes& a) {
  json out = json::array();
  for (uint8_t v : a) out.push_back(v);  // numbers, not nlohmann's "binary" type
  return out;
}

json to_json(const builtin_interfaces::msg::Time& t) {
  return {{"sec", t.sec()}, {"nanosec", t.nanosec()}};
}
json to_json(const std_msgs::msg::Header& h) {
  return {{"stamp", to_json(h.stamp())}, {"frame_id", h.frame_id()}};
}
json to_json(const geometry_msgs::msg::Vector3& v) {
  return {{"x", finite(v.x())}, {"y", finite(v.y())}, {"z", finite(v.z())}};
}
json to_json(const geometry_msgs::msg::Quaternion& q) {
  return {{"x", finite(q.x())}, {"y", finite(q.y())}, {"z", finite(q.z())}, {"w", finite(q.w())}};
}
json to_json(const geometry_msgs::msg::TransformStamped& t) {
  return {{"header", to_json(t.header())},
          {"child_frame_id", t.child_frame_id()},
          {"transform",
           {{"translation", to_json(t.transform().translation())},
            {"rotation", to_json(t.transform().rotation())}}}};
}
json to_json(const tf2_msgs::msg::TFMessage& m) {
  json transforms = json::array();
  for (const auto& t : m.transforms()) transforms.push_back(to_json(t));
  return {{"transforms", transforms}};
}
json to_json(const sensor_msgs::msg::PointCloud2& m) {
  json fields = json::array();
  for (const auto& f : m.fields()) {
    fields.push_back(
        {{"name", f.name()}, {"offset", f.offset()}, {"datatype", f.datatype()}, {"count", f.count()}});
  }
  return {{"header", to_json(m.header())},
          {"height", m.height()},
          {"width", m.width()},
          {"fields", fields},
          {"is_bigendian", m.is_bigendian()},
          {"point_step", m.point_step()},
          {"row_step", m.row_step()},
          {"data", bytes(m.data())},
          {"is_dense", m.is_dense()}};
}
json to_json(const sensor_msgs::msg::Image& m) {
  return {{"header", to_json(m.header())},
          {"height", m.height()},
          {"width", m.width()},
          {"encoding", m.encoding()},
          {"is_bigendian", m.is_bigendian()},
          {"step", m.step()},
          {"data", bytes(m.data())}};
}
json to_json(const sensor_msgs::msg::CameraInfo& m) {
  const auto& roi = m.roi();
  return {{"header", to_json(m.header())},
          {"height", m.height()},
          {"width", m.width()},
          {"distortion_model", m.distortion_model()},
          {"d", doubles(m.d())},
          {"k", doubles(m.k())},
          {"r", doubles(m.r())},
          {"p", doubles(m.p())},
          {"binning_x", m.binning_x()},
          {"binning_y", m.binning_y()},
          {"roi",
           {{"x_offset", roi.x_offset()},
            {"y_offset", roi.y_offset()},
            {"height", roi.height()},
            {"width", roi.width()},
            {"do_rectify", roi.do_rectify()}}}};
}
json to_json(const sensor_msgs::msg::Imu& m) {
  return {{"header", to_json(m.header())},
          {"orientation", to_json(m.orientation())},
          {"orientation_covariance", doubles(m.orientation_covariance())},
          {"angular_velocity", to_json(m.angular_velocity())},
          {"angular_velocity_covariance", doubles(m.angular_velocity_covariance())},
          {"linear_acceleration", to_json(m.linear_acceleration())},
          {"linear_acceleration_covariance", doubles(m.linear_acceleration_covariance())}};
}

// ---- the messages -------------------------------------------------------------------------------

std_msgs::msg::Header header(int32_t sec, uint32_t nanosec, const std::string& frame) {
  std_msgs::msg::Header h;
  h.stamp().sec(sec);
  h.stamp().nanosec(nanosec);
  h.frame_id(frame);
  return h;
}

sensor_msgs::msg::PointField point_field(const std::string& name, uint32_t offset, uint8_t datatype) {
  sensor_msgs::msg::PointField f;
  f.name(name);
  f.offset(offset);
  f.datatype(datatype);
  f.count(1);
  return f;
}

template <typename T>
void put(Bytes& data, std::size_t at, T v) {
  std::memcpy(data.data() + at, &v, sizeof v);  // little-endian host, is_bigendian = false
}

// A LiDAR cloud as the drivers publish it on /lidar/points: x, y, z, intensity (float32),
// ring (uint16, then 2 bytes of padding), time (float32, seconds since the scan start).
struct LidarCloud {
  sensor_msgs::msg::PointCloud2 msg;
  json points;  // per field, the value of every point as a reader computes it from the bytes
};

LidarCloud make_point_cloud() {
  constexpr uint32_t rings = 4;
  constexpr uint32_t columns = 75;  // 300 points
  constexpr uint32_t point_step = 24;
  namespace PF = sensor_msgs::msg::PointField_Constants;
  LidarCloud c;
  auto& m = c.msg;
  m.header(header(1718000123, 456789012, "lidar"));
  m.height(rings);
  m.width(columns);
  m.fields({point_field("x", 0, PF::FLOAT32), point_field("y", 4, PF::FLOAT32),
            point_field("z", 8, PF::FLOAT32), point_field("intensity", 12, PF::FLOAT32),
            point_field("ring", 16, PF::UINT16), point_field("time", 20, PF::FLOAT32)});
  m.is_bigendian(false);
  m.point_step(point_step);
  m.row_step(point_step * columns);
  Bytes data(std::size_t{point_step} * columns * rings, 0);
  json xs = json::array(), ys = json::array(), zs = json::array(), is = json::array(),
       ring_ids = json::array(), ts = json::array();
  for (uint32_t r = 0; r < rings; ++r) {
    const float elevation = -0.26f + 0.1733f * static_cast<float>(r);
    for (uint32_t col = 0; col < columns; ++col) {
      const float azimuth = 6.2831853f * static_cast<float>(col) / static_cast<float>(columns);
      const float range =
          3.0f + 0.37f * static_cast<float>((col * 7 + r * 3) % 11) + 0.001f * static_cast<float>(col);
      const float x = range * std::cos(elevation) * std::cos(azimuth);
      const float y = range * std::cos(elevation) * std::sin(azimuth);
      const float z = range * std::sin(elevation) - 1.0e-7f * static_cast<float>(col);
      const float intensity = static_cast<float>((col * 37 + r * 101) % 256) / 3.0f;
      const auto ring = static_cast<uint16_t>(r);
      const float t = 1.0e-4f * static_cast<float>(col) + 2.5e-6f * static_cast<float>(r);
      const std::size_t at = (std::size_t{r} * columns + col) * point_step;
      put(data, at + 0, x);
      put(data, at + 4, y);
      put(data, at + 8, z);
      put(data, at + 12, intensity);
      put(data, at + 16, ring);
      put(data, at + 20, t);
      xs.push_back(static_cast<double>(x));
      ys.push_back(static_cast<double>(y));
      zs.push_back(static_cast<double>(z));
      is.push_back(static_cast<double>(intensity));
      ring_ids.push_back(ring);
      ts.push_back(static_cast<double>(t));
    }
  }
  m.data(std::move(data));
  m.is_dense(true);
  c.points = {{"x", xs}, {"y", ys}, {"z", zs}, {"intensity", is}, {"ring", ring_ids}, {"time", ts}};
  return c;
}

// rgb8 with an odd width and rows padded to 4 bytes: step (52) is not width * 3 (51).
sensor_msgs::msg::Image make_image() {
  sensor_msgs::msg::Image m;
  m.header(header(1718000123, 999999999, "camera_color_optical_frame"));
  m.height(7);
  m.width(17);
  m.encoding("rgb8");
  m.is_bigendian(0);
  m.step(52);
  Bytes data(std::size_t{m.step()} * m.height());
  for (std::size_t i = 0; i < data.size(); ++i) {
    data[i] = static_cast<uint8_t>((i * 31 + i / 52 * 7) % 251);
  }
  m.data(std::move(data));
  return m;
}

// A RealSense-like colour camera, 2x2 binning and a region of interest.
sensor_msgs::msg::CameraInfo make_camera_info() {
  sensor_msgs::msg::CameraInfo m;
  m.header(header(1718000124, 1, "camera_color_optical_frame"));
  m.height(720);
  m.width(1280);
  m.distortion_model("plumb_bob");
  m.d({-0.0563287813961506, 0.0671425461769104, -0.000323604722507298, 0.000811374606564641,
       -0.0215614233165979});
  m.k({912.4862060546875, 0.0, 645.3338623046875, 0.0, 911.8043823242188, 367.22314453125, 0.0, 0.0, 1.0});
  m.r({0.9999813437461853, -0.004861198738217354, 0.003718167357146740, 0.004849632084369659,
       0.9999813437461853, 0.003104412695392966, -0.003733221907168627, -0.003086283244192600,
       0.9999882578849792});
  m.p({912.4862060546875, 0.0, 645.3338623046875, -45.62431030273437, 0.0, 911.8043823242188, 367.22314453125,
       0.1, 0.0, 0.0, 1.0, 1.0 / 3.0});
  m.binning_x(2);
  m.binning_y(2);
  m.roi().x_offset(16);
  m.roi().y_offset(8);
  m.roi().height(352);
  m.roi().width(624);
  m.roi().do_rectify(true);
  return m;
}

sensor_msgs::msg::Imu make_imu() {
  sensor_msgs::msg::Imu m;
  m.header(header(1718000125, 250000000, "imu_link"));
  const double n = std::sqrt(0.01 * 0.01 + 0.02 * 0.02 + 0.7 * 0.7 + 0.71 * 0.71);
  m.orientation().x(0.01 / n);
  m.orientation().y(-0.02 / n);
  m.orientation().z(0.7 / n);
  m.orientation().w(0.71 / n);
  m.angular_velocity().x(0.0012);
  m.angular_velocity().y(-0.0345);
  m.angular_velocity().z(1.25e-3);
  m.linear_acceleration().x(0.1234);
  m.linear_acceleration().y(-0.0567);
  m.linear_acceleration().z(9.80665);
  for (std::size_t i = 0; i < 9; ++i) {
    const double k = static_cast<double>(i);
    m.orientation_covariance()[i] = 1.0e-4 * (k + 1.0) + 1.0e-7 * k * k;
    m.angular_velocity_covariance()[i] = 2.0e-5 * (k + 1.0) - 3.0e-9 * k;
    m.linear_acceleration_covariance()[i] = 0.017 + 1.0e-3 * k + 1.0 / (k + 7.0);
  }
  return m;
}

geometry_msgs::msg::TransformStamped transform(const std::string& parent, const std::string& child,
                                               std::array<double, 3> t, std::array<double, 4> q) {
  geometry_msgs::msg::TransformStamped s;
  s.header(header(1718000000, 5, parent));
  s.child_frame_id(child);
  s.transform().translation().x(t[0]);
  s.transform().translation().y(t[1]);
  s.transform().translation().z(t[2]);
  s.transform().rotation().x(q[0]);
  s.transform().rotation().y(q[1]);
  s.transform().rotation().z(q[2]);
  s.transform().rotation().w(q[3]);
  return s;
}

// /tf_static: base_link -> lidar, base_link -> camera_link -> camera_color_optical_frame (REP-103).
tf2_msgs::msg::TFMessage make_tf() {
  tf2_msgs::msg::TFMessage m;
  m.transforms(
      {transform("base_link", "lidar", {0.42, 0.0, 1.275}, {0.0, 0.0, 0.0087265, 0.9999619}),
       transform("base_link", "camera_link", {0.515, -0.0325, 0.98}, {0.0, 0.0871557, 0.0, 0.9961947}),
       transform("camera_link", "camera_color_optical_frame", {0.0, 0.015, 0.0}, {-0.5, 0.5, -0.5, 0.5})});
  return m;
}

// ---- CDR through our PubSubTypes ----------------------------------------------------------------

template <typename PubSub, typename Msg>
Bytes serialize(Msg msg) {
  PubSub type;
  SerializedPayload_t payload(type.getSerializedSizeProvider(&msg)());
  if (!type.serialize(&msg, &payload)) {
    throw std::runtime_error("serialize failed");
  }
  return Bytes(payload.data, payload.data + payload.length);
}

template <typename PubSub, typename Msg>
std::optional<Msg> deserialize(const Bytes& bytes) {
  PubSub type;
  SerializedPayload_t payload(static_cast<uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<uint32_t>(bytes.size());
  Msg msg;
  if (!type.deserialize(&payload, &msg)) {
    return std::nullopt;
  }
  return msg;
}

void write_file(const fs::path& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary);
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

Bytes read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Path of the first difference between two JSON values ("" when equal).
std::string first_difference(const json& expected, const json& actual, const std::string& path) {
  if (expected.type() != actual.type() && !(expected.is_number() && actual.is_number())) {
    return path + " (type " + expected.type_name() + " vs " + actual.type_name() + ")";
  }
  if (expected.is_object()) {
    for (const auto& [key, value] : expected.items()) {
      if (!actual.contains(key)) return path + "." + key + " (missing)";
      if (auto d = first_difference(value, actual.at(key), path + "." + key); !d.empty()) return d;
    }
    for (const auto& [key, value] : actual.items()) {
      if (!expected.contains(key)) return path + "." + key + " (unexpected)";
    }
    return "";
  }
  if (expected.is_array()) {
    if (expected.size() != actual.size()) {
      return path + " (length " + std::to_string(expected.size()) + " vs " + std::to_string(actual.size()) +
             ")";
    }
    for (std::size_t i = 0; i < expected.size(); ++i) {
      if (auto d = first_difference(expected[i], actual[i], path + "[" + std::to_string(i) + "]");
          !d.empty()) {
        return d;
      }
    }
    return "";
  }
  if (expected != actual) {
    const auto show = [](const json& v) { return v.dump(-1, ' ', false, json::error_handler_t::replace); };
    return path + " (" + show(expected) + " vs " + show(actual) + ")";
  }
  return "";
}

struct Case {
  std::string name;      // file stem
  std::string ros_type;  // "sensor_msgs/msg/PointCloud2"
  json extra;            // more expected values for the JS side (PointCloud2: decoded points)
  Bytes cdr;             // our serialisation
  json message;          // the values, as JSON
  // Decodes bytes with our PubSubType; returns the values as JSON, or nullopt if it failed.
  std::function<std::optional<json>(const Bytes&)> decode;
  std::function<bool(const Bytes&)> equal;  // decoded == original (generated operator==)
};

template <typename PubSub, typename Msg>
Case make_case(std::string name, std::string ros_type, const Msg& msg, json extra = json::object()) {
  Case c;
  c.name = std::move(name);
  c.ros_type = std::move(ros_type);
  c.extra = std::move(extra);
  c.cdr = serialize<PubSub>(msg);
  c.message = to_json(msg);
  c.decode = [](const Bytes& b) -> std::optional<json> {
    auto m = deserialize<PubSub, Msg>(b);
    if (!m) return std::nullopt;
    return to_json(*m);
  };
  c.equal = [msg](const Bytes& b) {
    auto m = deserialize<PubSub, Msg>(b);
    return m && *m == msg;
  };
  return c;
}

std::vector<Case> all_cases() {
  LidarCloud cloud = make_point_cloud();
  std::vector<Case> cases;
  cases.push_back(make_case<sensor_msgs::msg::PointCloud2PubSubType>(
      "point_cloud2", "sensor_msgs/msg/PointCloud2", cloud.msg, json{{"points", cloud.points}}));
  cases.push_back(
      make_case<sensor_msgs::msg::ImagePubSubType>("image", "sensor_msgs/msg/Image", make_image()));
  cases.push_back(make_case<sensor_msgs::msg::CameraInfoPubSubType>(
      "camera_info", "sensor_msgs/msg/CameraInfo", make_camera_info()));
  cases.push_back(make_case<sensor_msgs::msg::ImuPubSubType>("imu", "sensor_msgs/msg/Imu", make_imu()));
  cases.push_back(
      make_case<tf2_msgs::msg::TFMessagePubSubType>("tf_message", "tf2_msgs/msg/TFMessage", make_tf()));
  return cases;
}

int write_mode(const fs::path& dir) {
  fs::create_directories(dir);
  const auto cases = all_cases();
  for (const auto& c : cases) {
    // Stale output of an earlier run must not stand in for this one.
    for (const char* suffix : {".cdr", ".json", ".from_js.cdr"}) fs::remove(dir / (c.name + suffix));
    write_file(dir / (c.name + ".cdr"), std::string(c.cdr.begin(), c.cdr.end()));
    json doc = {{"type", c.ros_type}, {"message", c.message}};
    doc.update(c.extra);
    write_file(dir / (c.name + ".json"), doc.dump(1) + "\n");
    std::cout << "wrote " << c.name << ".cdr (" << c.cdr.size() << " bytes, " << c.ros_type << ") and "
              << c.name << ".json\n";
  }
  return 0;
}

int check_mode(const fs::path& dir) {
  int failures = 0;
  const auto cases = all_cases();
  for (const auto& c : cases) {
    const fs::path path = dir / (c.name + ".from_js.cdr");
    if (!fs::exists(path)) {
      std::cerr << "FAIL " << c.name << ": " << path << " missing (rosmsg2_interop.mjs writes it)\n";
      ++failures;
      continue;
    }
    const Bytes js = read_file(path);
    const auto decoded = c.decode(js);
    if (!decoded) {
      std::cerr << "FAIL " << c.name << ": our " << c.ros_type << " PubSubType could not deserialize "
                << js.size() << " bytes from @foxglove/rosmsg2-serialization\n";
      ++failures;
      continue;
    }
    if (auto d = first_difference(c.message, *decoded, c.name); !d.empty()) {
      std::cerr << "FAIL " << c.name << ": first differing field " << d << " (expected vs decoded)\n";
      ++failures;
      continue;
    }
    if (!c.equal(js)) {
      std::cerr << "FAIL " << c.name << ": fields print equal but operator== says the messages differ\n";
      ++failures;
      continue;
    }
    // The npm writer and our writer must agree to the byte (padding included: both write zeros).
    if (js != c.cdr) {
      std::size_t at = 0;
      while (at < js.size() && at < c.cdr.size() && js[at] == c.cdr[at]) ++at;
      std::cerr << "FAIL " << c.name << ": values equal but bytes differ from ours at offset " << at
                << " (npm " << js.size() << " bytes, ours " << c.cdr.size() << ")\n";
      ++failures;
      continue;
    }
    std::cout << "ok   " << c.name << ": " << js.size() << " bytes from MessageWriter decode to the expected "
              << c.ros_type << " (byte-identical to ours)\n";
  }
  if (failures != 0) {
    std::cerr << failures << " of " << cases.size() << " messages failed\n";
    return 1;
  }
  std::cout << "all " << cases.size() << " messages from @foxglove/rosmsg2-serialization decode correctly\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv, argv + argc);
  if (args.size() != 3 || (args[1] != "write" && args[1] != "check")) {
    std::cerr << "usage: " << (args.empty() ? "npm_interop_messages" : args[0]) << " write|check <dir>\n";
    return 2;
  }
  try {
    return args[1] == "write" ? write_mode(args[2]) : check_mode(args[2]);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
