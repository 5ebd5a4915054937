// MCAP interop with @mcap/core (see README.md here).
//
//   recording_interop write DIR   records a graph's messages with our Recorder component into
//                                 DIR/ours_{zstd,lz4,none}.mcap and writes DIR/ours.json (every published
//                                 message: topic, type, CDR bytes as hex, field values to check)
//   recording_interop check DIR   reads DIR/js_*.mcap (written by @mcap/core) with our reader and compares
//                                 them with DIR/js_expect.json: counts per topic, attachments, metadata,
//                                 summary, compression, the Imu field values (our deserialisation)
// Exit 1 with what differs.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "corn_msgs/msg/CornFeatures.h"
#include "cornfusion/recording/mcap.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/message_types.hpp"
#include "rosgraph_msgs/msg/Clock.h"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"
#include "tf2_msgs/msg/TFMessage.h"

using json = nlohmann::json;
using namespace cornfusion;

namespace {

[[noreturn]] void fail(const std::string& what) {
  std::cerr << "FAIL: " << what << "\n";
  std::exit(1);
}

std::string hex(const std::vector<uint8_t>& b) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (uint8_t x : b) {
    s += d[x >> 4];
    s += d[x & 15];
  }
  return s;
}

/// Publishes the messages the test hands it.
class Source : public runtime::Component {
 public:
  explicit Source(const runtime::ComponentContext& ctx) : Component(ctx) {
    const auto sensor = runtime::Qos::sensor_data();
    cloud = publisher<sensor_msgs::msg::PointCloud2>("/lidar/points", sensor);
    image = publisher<sensor_msgs::msg::Image>("/camera/color/image_raw", sensor);
    info = publisher<sensor_msgs::msg::CameraInfo>("/camera/color/camera_info", sensor);
    imu = publisher<sensor_msgs::msg::Imu>("/imu/data", sensor);
    tf = publisher<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched());
    clock = publisher<rosgraph_msgs::msg::Clock>("/clock");
    features = publisher<corn_msgs::msg::CornFeatures>("/corn/features");
  }
  runtime::Publisher<sensor_msgs::msg::PointCloud2> cloud;
  runtime::Publisher<sensor_msgs::msg::Image> image;
  runtime::Publisher<sensor_msgs::msg::CameraInfo> info;
  runtime::Publisher<sensor_msgs::msg::Imu> imu;
  runtime::Publisher<tf2_msgs::msg::TFMessage> tf;
  runtime::Publisher<rosgraph_msgs::msg::Clock> clock;
  runtime::Publisher<corn_msgs::msg::CornFeatures> features;
};

void stamp(std_msgs::msg::Header& h, int32_t sec, uint32_t nsec, const std::string& frame, json& checks) {
  h.stamp().sec(sec);
  h.stamp().nanosec(nsec);
  h.frame_id(frame);
  checks["header.stamp.sec"] = sec;
  checks["header.stamp.nsec"] = nsec;  // @foxglove/rosmsg reads builtin_interfaces/Time as {sec, nsec}
  checks["header.frame_id"] = frame;
}

int write(const std::string& dir) {
  std::filesystem::create_directories(dir);
  runtime::load_component_libraries({CORNFUSION_COMPONENT_DIR});
  runtime::ContainerOptions co;
  co.dds.enabled = false;
  co.diagnostics_period_s = 0.0;
  runtime::Container c(co);
  runtime::ComponentOptions so;
  so.name = "source";
  auto& src = c.add<Source>(so);
  std::vector<runtime::Component*> recorders;
  for (const char* comp : {"zstd", "lz4", "none"}) {
    runtime::ComponentOptions ro;
    ro.name = std::string("recorder_") + comp;
    ro.parameters = runtime::ParamValues{{"output", dir + "/ours_" + comp + ".mcap"}, {"all", true},
                                         {"compression", std::string(comp)}, {"chunk_size_kb", int64_t{2}},
                                         {"discovery_period_s", 0.01}};
    recorders.push_back(&c.add("cornfusion::recording::Recorder", ro));
  }
  c.start();
  // Every recorder subscribed to all 7 topics.
  if (!runtime::Container::wait_for([&] {
        std::size_t subs = 0;
        for (const auto& e : c.endpoints()) subs += !e.is_publisher;
        return subs == 7 * recorders.size();
      }, std::chrono::seconds(20))) {
    fail("the recorders did not subscribe to every topic");
  }
  json messages = json::array();
  uint64_t published = 0;
  auto note = [&](const char* topic, const char* type, const void* m, json checks) {
    std::vector<uint8_t> b;
    runtime::find_message_type(type)->serialize(m, b);
    messages.push_back({{"topic", topic}, {"type", type}, {"cdr", hex(b)}, {"checks", checks}});
    ++published;
  };
  auto wait_recorded = [&] {
    for (runtime::Component* r : recorders) {
      if (!runtime::Container::wait_for([&] { auto m = r->counters(); return m["messages"] == published; },
                                        std::chrono::seconds(20))) {
        fail(r->name() + " did not record every message");
      }
    }
  };
  {
    tf2_msgs::msg::TFMessage tf;
    json checks;
    for (int i = 0; i < 3; ++i) {
      geometry_msgs::msg::TransformStamped t;
      t.header().frame_id("base_link");
      t.child_frame_id(i == 0 ? "lidar" : i == 1 ? "camera_link" : "camera_color_optical_frame");
      t.transform().translation().x(0.1 * (i + 1));
      t.transform().rotation().w(1.0);
      tf.transforms().push_back(t);
    }
    checks["transforms[2].child_frame_id"] = "camera_color_optical_frame";
    checks["transforms[1].transform.translation.x"] = 0.2;
    checks["transforms.length"] = 3;
    note("/tf_static", "tf2_msgs/msg/TFMessage", &tf, checks);
    src.tf.publish(std::move(tf));
  }
  for (int k = 0; k < 6; ++k) {
    const int32_t sec = 1700000000 + k;
    const uint32_t nsec = 123456789u + static_cast<uint32_t>(k);
    {
      rosgraph_msgs::msg::Clock m;
      m.clock().sec(sec);
      m.clock().nanosec(nsec);
      note("/clock", "rosgraph_msgs/msg/Clock", &m, {{"clock.sec", sec}, {"clock.nsec", nsec}});
      src.clock.publish(std::move(m));
    }
    {
      sensor_msgs::msg::Imu m;
      json checks;
      stamp(m.header(), sec, nsec, "imu_link", checks);
      m.orientation().w(1.0);
      m.linear_acceleration().z(9.80665 + 0.001 * k);
      for (std::size_t i = 0; i < 9; ++i) m.orientation_covariance()[i] = 1e-4 * static_cast<double>(i + 1) + 1e-7 * k;
      checks["linear_acceleration.z"] = m.linear_acceleration().z();
      checks["orientation_covariance[5]"] = m.orientation_covariance()[5];
      note("/imu/data", "sensor_msgs/msg/Imu", &m, checks);
      src.imu.publish(std::move(m));
    }
    if (k % 2 == 0) {
      sensor_msgs::msg::PointCloud2 m;
      json checks;
      stamp(m.header(), sec, nsec, "lidar", checks);
      const char* names[] = {"x", "y", "z", "intensity"};
      for (uint32_t i = 0; i < 4; ++i) {
        sensor_msgs::msg::PointField f;
        f.name(names[i]);
        f.offset(4 * i);
        f.datatype(7);
        f.count(1);
        m.fields().push_back(f);
      }
      m.height(1);
      m.width(static_cast<uint32_t>(100 + k));
      m.point_step(16);
      m.row_step(16 * m.width());
      m.is_dense(true);
      std::vector<uint8_t> data(m.row_step());
      for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<uint8_t>((i * 31 + static_cast<std::size_t>(k)) & 0xFF);
      checks["data[17]"] = data[17];
      checks["data.length"] = data.size();
      m.data(std::move(data));
      checks["width"] = m.width();
      checks["fields[3].name"] = "intensity";
      checks["fields[2].offset"] = 8;
      checks["is_dense"] = true;
      note("/lidar/points", "sensor_msgs/msg/PointCloud2", &m, checks);
      src.cloud.publish(std::move(m));
    }
    if (k % 3 == 0) {
      sensor_msgs::msg::Image m;
      json checks;
      stamp(m.header(), sec, nsec, "camera_color_optical_frame", checks);
      m.height(6);
      m.width(17);
      m.encoding("rgb8");
      m.step(52);
      std::vector<uint8_t> data(6 * 52);
      for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<uint8_t>(i ^ 0x5A);
      checks["data[51]"] = data[51];
      m.data(std::move(data));
      checks["encoding"] = "rgb8";
      checks["step"] = 52;
      note("/camera/color/image_raw", "sensor_msgs/msg/Image", &m, checks);
      src.image.publish(std::move(m));
      sensor_msgs::msg::CameraInfo ci;
      json cchecks;
      stamp(ci.header(), sec, nsec, "camera_color_optical_frame", cchecks);
      ci.distortion_model("plumb_bob");
      ci.d({0.1, -0.2, 0.001, 0.002, 0.0});
      ci.k()[0] = 610.5;
      ci.k()[4] = 611.25;
      ci.roi().do_rectify(true);
      cchecks["distortion_model"] = "plumb_bob";
      cchecks["k[4]"] = 611.25;
      cchecks["d[1]"] = -0.2;
      cchecks["roi.do_rectify"] = true;
      note("/camera/color/camera_info", "sensor_msgs/msg/CameraInfo", &ci, cchecks);
      src.info.publish(std::move(ci));
    }
    {
      corn_msgs::msg::CornFeatures m;
      json checks;
      stamp(m.header(), sec, nsec, "base_link", checks);
      corn_msgs::msg::CornFeature stalk;
      stalk.id(7);
      stalk.object_class(2);
      stalk.mean_distance_m(0.8 + 0.01 * k);
      stalk.flags(4);
      stalk.fragment_ids({3, 5});
      geometry_msgs::msg::Point32 p;
      p.x(0.015625f * static_cast<float>(k + 1));
      p.y(-0.1f);
      stalk.hull().hull({p, p, p});
      stalk.hull().alpha(0.05);
      m.stalks().push_back(stalk);
      checks["stalks[0].mean_distance_m"] = stalk.mean_distance_m();
      checks["stalks[0].hull.hull[2].x"] = static_cast<double>(p.x());
      checks["stalks[0].hull.hull[1].y"] = static_cast<double>(p.y());
      checks["stalks[0].fragment_ids[1]"] = 5;
      checks["leaves.length"] = 0;
      note("/corn/features", "corn_msgs/msg/CornFeatures", &m, checks);
      src.features.publish(std::move(m));
    }
    wait_recorded();  // keeps each topic's order and spreads the log times
  }
  c.shutdown(true);
  std::ofstream(dir + "/ours.json") << json{{"messages", messages}}.dump(1) << "\n";
  std::cout << "recorded " << published << " messages into ours_{zstd,lz4,none}.mcap\n";
  return 0;
}

class Check : public recording::McapVisitor {
 public:
  std::map<uint16_t, recording::McapChannel> channels;
  std::map<uint16_t, std::string> schemas;
  std::vector<std::shared_ptr<const sensor_msgs::msg::Imu>> imu;
  std::vector<std::string> errors;
  void on_schema(const recording::McapSchema& s) override { schemas[s.id] = s.name; }
  void on_channel(const recording::McapChannel& c) override { channels[c.id] = c; }
  void on_message(const recording::McapMessage& m) override {
    const auto& c = channels.at(m.channel_id);
    if (c.topic != "/imu/data") return;
    const auto* t = runtime::find_message_type(schemas.at(c.schema_id));
    if (!t) fail("no type " + schemas.at(c.schema_id));
    imu.push_back(std::static_pointer_cast<const sensor_msgs::msg::Imu>(t->deserialize(m.data, m.size)));
  }
  void on_error(const recording::McapError& e) override { errors.push_back(e.what()); }
};

int check(const std::string& dir) {
  std::ifstream in(dir + "/js_expect.json");
  if (!in) fail(dir + "/js_expect.json is missing (the node step writes it)");
  const json expect = json::parse(in);
  for (const json& f : expect["files"]) {
    const std::string name = f["name"];
    const std::string file = dir + "/" + name;
    const recording::McapInfo info = recording::mcap_info(file);
    const std::string text = recording::format_info(file, info);
    if (!info.errors.empty()) fail(name + ": our reader reports: " + info.errors.front());
    if (info.read.truncated) fail(name + ": read as truncated");
    if (info.messages != f["messages"].get<uint64_t>()) fail(name + ": " + std::to_string(info.messages) + " messages");
    if (text.find("\nmessages: " + std::to_string(info.messages) + "\n") == std::string::npos) fail(name + ": info text:\n" + text);
    for (const auto& [topic, n] : f["topics"].items()) {
      bool found = false;
      for (const auto& t : info.topics) {
        if (t.topic != topic) continue;
        found = true;
        if (t.messages != n.get<uint64_t>()) fail(name + ": " + std::to_string(t.messages) + " messages on " + topic);
        if (topic == "/notes" && !t.schema_name.empty()) fail(name + ": /notes should be schemaless");
        if (topic == "/imu/data" && (t.schema_name != "sensor_msgs/msg/Imu" || t.schema_encoding != "ros2msg")) {
          fail(name + ": /imu/data schema " + t.schema_name + " / " + t.schema_encoding);
        }
      }
      if (!found) fail(name + ": no topic " + topic);
    }
    if (info.attachments != f["attachments"].get<uint64_t>()) fail(name + ": attachments " + std::to_string(info.attachments));
    if (info.metadata != f["metadata"].get<uint64_t>()) fail(name + ": metadata " + std::to_string(info.metadata));
    if (info.read.has_summary != f["summary"].get<bool>()) fail(name + ": summary " + std::to_string(info.read.has_summary));
    if (f["compression"].is_null()) {
      if (info.chunks != 0) fail(name + ": chunks in an unchunked file");
    } else if (info.chunks == 0 || info.chunk_compressions.size() != 1 ||
               info.chunk_compressions.begin()->first != f["compression"].get<std::string>()) {
      fail(name + ": chunks / compression differ:\n" + text);
    }
    Check c;
    recording::read_mcap(file, c);
    const json& want = f["imu"];
    if (c.imu.size() != want.size()) fail(name + ": " + std::to_string(c.imu.size()) + " Imu messages decoded");
    for (std::size_t i = 0; i < want.size(); ++i) {
      const auto& m = *c.imu[i];
      const json& w = want[i];
      const std::string where = name + ": Imu " + std::to_string(i);
      if (m.header().frame_id() != w["frame_id"].get<std::string>()) fail(where + ": frame_id " + m.header().frame_id());
      if (m.header().stamp().sec() != w["sec"].get<int32_t>() || m.header().stamp().nanosec() != w["nanosec"].get<uint32_t>()) {
        fail(where + ": stamp");
      }
      if (m.orientation().z() != w["orientation_z"].get<double>()) fail(where + ": orientation.z");
      if (m.linear_acceleration().z() != w["linear_acceleration_z"].get<double>()) fail(where + ": linear_acceleration.z");
      for (std::size_t j = 0; j < 9; ++j) {
        if (m.orientation_covariance()[j] != w["orientation_covariance"][j].get<double>()) fail(where + ": covariance");
      }
    }
    std::cout << name << ": our reader agrees (" << info.messages << " messages, " << info.chunks << " chunks, "
              << info.attachments << " attachment, " << info.metadata << " metadata, summary "
              << (info.read.has_summary ? "yes" : "no") << "; Imu values decoded by our deserialiser)\n";
  }
  std::cout << "OK\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: recording_interop write|check DIR\n";
    return 2;
  }
  const std::string mode = argv[1];
  try {
    if (mode == "write") return write(argv[2]);
    if (mode == "check") return check(argv[2]);
  } catch (const std::exception& e) {
    fail(e.what());
  }
  std::cerr << "usage: recording_interop write|check DIR\n";
  return 2;
}
