// bench_recording: the recorder's write path (CDR serialisation of each message + McapWriter: chunking,
// CRC32, compression, write) for the default rig's sensor topics, against the raw write speed of the disk
// (the same CDR bytes with fwrite), in one run, to the same directory, fsync'ed at the end in both cases.
//   build/bin/bench_recording [SIM_SECONDS=4] [DIR=/tmp]
// The rig (SimulationParams' defaults, scenario drive): per sim second 30 colour frames 640x480 rgb8, 30
// aligned depth frames 16UC1, 30 CameraInfo, 10 LiDAR sweeps (16 rings, x y z intensity ring time, 24-byte
// points), 200 Imu. Content: 3 camera frames and 2 LiDAR sweeps rendered by the simulator, cycled (repeats
// lie further apart than zstd level 1 looks back, so they do not flatter the compression).
// Input MB/s counts the uncompressed CDR bytes; the ratio column divides by the raw write's MB/s; "x real
// time" is how many sim seconds of the rig are recorded per second.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cornfusion/common/image.hpp"
#include "cornfusion/recording/mcap.hpp"
#include "cornfusion/recording/ros2_bag.hpp"
#include "cornfusion/runtime/message_types.hpp"
#include "cornfusion/sim/simulation.hpp"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"

#include "bench_machine.hpp"

namespace fs = std::filesystem;
using namespace cornfusion;

namespace {

using cornfusion::bench::cpu_model;
using cornfusion::bench::load_average;




void fsync_path(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

sensor_msgs::msg::PointCloud2 to_cloud(const sim::LidarScan& scan) {
  sensor_msgs::msg::PointCloud2 m;
  m.header().frame_id("lidar");
  const char* names[] = {"x", "y", "z", "intensity", "ring", "time"};
  const uint32_t offsets[] = {0, 4, 8, 12, 16, 20};
  const uint8_t types[] = {7, 7, 7, 7, 4, 7};
  for (int i = 0; i < 6; ++i) {
    sensor_msgs::msg::PointField f;
    f.name(names[i]);
    f.offset(offsets[i]);
    f.datatype(types[i]);
    f.count(1);
    m.fields().push_back(f);
  }
  const auto n = static_cast<uint32_t>(scan.size());
  m.height(1);
  m.width(n);
  m.point_step(24);
  m.row_step(24 * n);
  std::vector<uint8_t> data(static_cast<std::size_t>(24) * n, 0);
  for (uint32_t i = 0; i < n; ++i) {
    uint8_t* p = data.data() + static_cast<std::size_t>(24) * i;
    std::memcpy(p, &scan.x_m[i], 4);
    std::memcpy(p + 4, &scan.y_m[i], 4);
    std::memcpy(p + 8, &scan.z_m[i], 4);
    const float intensity = scan.intensity[i];
    std::memcpy(p + 12, &intensity, 4);
    const uint16_t ring = static_cast<uint16_t>(scan.ring[i]);
    std::memcpy(p + 16, &ring, 2);
    const float t = scan.time_s[i];
    std::memcpy(p + 20, &t, 4);
  }
  m.data(std::move(data));
  m.is_dense(true);
  return m;
}

struct Item {
  int channel;  // index into the topics
  const void* message;
  const runtime::MessageType* type;
  uint64_t t;
};

}  // namespace

int main(int argc, char** argv) {
  const double sim_seconds = argc > 1 ? std::atof(argv[1]) : 4.0;
  const std::string dir = argc > 2 ? argv[2] : fs::temp_directory_path().string();
  std::printf("machine: %s, load average %s; writing to %s\n", cpu_model().c_str(), load_average().c_str(), dir.c_str());

  // ---- the rig's messages ----
  sim::SimulationParams p;  // the default rig, scenario drive
  sim::Simulation s(p);
  std::vector<sensor_msgs::msg::Image> color, depth;
  for (int64_t k : {0, 15, 30}) {
    const sim::CameraShot shot = s.camera_frame(k);
    std_msgs::msg::Header h;
    h.frame_id("camera_color_optical_frame");
    color.push_back(common::from_mat(shot.frame.rgb8, "rgb8", h));
    depth.push_back(common::from_mat(shot.frame.depth_mm, "16UC1", h));
  }
  std::vector<sensor_msgs::msg::PointCloud2> clouds;
  for (int64_t k : {0, 1}) clouds.push_back(to_cloud(s.lidar_sweep(k).scan));
  sensor_msgs::msg::CameraInfo info;
  info.header().frame_id("camera_color_optical_frame");
  info.width(static_cast<uint32_t>(p.camera_width));
  info.height(static_cast<uint32_t>(p.camera_height));
  info.distortion_model("plumb_bob");
  info.d(std::vector<double>(5, 0.0));
  sensor_msgs::msg::Imu imu;
  imu.header().frame_id("imu_link");
  imu.linear_acceleration().z(9.81);

  const char* topics[] = {"/camera/color/image_raw", "/camera/aligned_depth_to_color/image_raw",
                          "/camera/color/camera_info", "/lidar/points", "/imu/data"};
  const char* types[] = {"sensor_msgs/msg/Image", "sensor_msgs/msg/Image", "sensor_msgs/msg/CameraInfo",
                         "sensor_msgs/msg/PointCloud2", "sensor_msgs/msg/Imu"};
  std::vector<Item> items;  // in time order
  const auto ns = static_cast<uint64_t>(sim_seconds * 1e9);
  for (uint64_t t = 0; t < ns; t += 5'000'000) {  // the IMU's 5 ms grid: every other rate divides it
    const auto* img = runtime::find_message_type(types[0]);
    if ((t % 33'333'333) < 5'000'000) {  // the one grid point in each 1/30 s: 30 Hz
      const std::size_t f = static_cast<std::size_t>((t / 33'333'333) % 3);
      items.push_back({0, &color[f], img, t});
      items.push_back({1, &depth[f], img, t});
      items.push_back({2, &info, runtime::find_message_type(types[2]), t});
    }
    if (t % 100'000'000 == 0) items.push_back({3, &clouds[(t / 100'000'000) % 2], runtime::find_message_type(types[3]), t});
    items.push_back({4, &imu, runtime::find_message_type(types[4]), t});
  }
  // The CDR bytes, for the raw baseline (the recorder serialises itself, inside its timing).
  std::vector<std::vector<uint8_t>> bytes(items.size());
  uint64_t total = 0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    items[i].type->serialize(items[i].message, bytes[i]);
    total += bytes[i].size();
  }
  const double mb = static_cast<double>(total) / 1e6;
  std::printf("%.1f sim s of the rig: %zu messages, %.1f MB of CDR (%.1f MB per sim second)\n\n", sim_seconds,
              items.size(), mb, mb / sim_seconds);
  // Rounds of every variant, interleaved (the machine is shared: its load drifts); medians reported.
  const int rounds = 3;
  struct Result {
    std::vector<double> seconds;
    double file_mb = 0.0;
  };
  const char* names[] = {"raw fwrite of the CDR bytes", "recorder, zstd level 1", "recorder, lz4",
                         "recorder, uncompressed chunks"};
  const recording::Compression comps[] = {recording::Compression::kNone, recording::Compression::kZstd,
                                          recording::Compression::kLz4, recording::Compression::kNone};
  Result results[4];
  for (int r = 0; r < rounds; ++r) {
    for (int v = 0; v < 4; ++v) {
      const std::string f = dir + (v == 0 ? "/bench_recording_raw.bin" : "/bench_recording.mcap");
      const auto t0 = std::chrono::steady_clock::now();
      if (v == 0) {  // raw: the same bytes, fwrite
        std::FILE* out = std::fopen(f.c_str(), "wb");
        if (!out) {
          std::perror(f.c_str());
          return 1;
        }
        for (const auto& b : bytes) std::fwrite(b.data(), 1, b.size(), out);
        std::fclose(out);
      } else {  // the recorder's path: serialise each message, McapWriter
        recording::McapWriterOptions o;
        o.compression = comps[v];
        recording::McapWriter w(f, o);
        uint16_t ch[5];
        uint16_t schema[5] = {0, 0, 0, 0, 0};
        for (int i = 0; i < 5; ++i) {
          const auto* t = runtime::find_message_type(types[i]);
          schema[i] = (i == 1) ? schema[0] : w.add_schema(types[i], recording::kRos2SchemaEncoding, t->definition);
          ch[i] = w.add_channel(schema[i], topics[i], recording::kCdrEncoding,
                                {{recording::kOfferedQosKey, recording::offered_qos_profiles_yaml({recording::QosProfile{}})}});
        }
        std::vector<uint8_t> buffer;
        for (const Item& it : items) {
          it.type->serialize(it.message, buffer);
          w.write(ch[it.channel], it.t, it.t, buffer.data(), buffer.size());
        }
        w.close();
      }
      fsync_path(f);
      results[v].seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      results[v].file_mb = static_cast<double>(fs::file_size(f)) / 1e6;
      fs::remove(f);
    }
  }
  std::printf("%-34s %10s %8s %12s %12s %12s\n", "variant (median of 3)", "MB/s in", "vs raw", "file MB", "compression",
              "x real time");
  double raw_s = 0.0;
  for (int v = 0; v < 4; ++v) {
    auto s_sorted = results[v].seconds;
    std::sort(s_sorted.begin(), s_sorted.end());
    const double med = s_sorted[s_sorted.size() / 2];
    if (v == 0) raw_s = med;
    std::printf("%-34s %10.0f %8.2f %12.1f %11.2fx %12.1f\n", names[v], mb / med, raw_s / med, results[v].file_mb,
                mb / results[v].file_mb, sim_seconds / med);
  }
  return 0;
}
