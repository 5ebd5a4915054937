// cornfusion::sync::FusionSync (DESIGN §5 step 2): pairs each LiDAR scan (the reference) with the camera
// frame nearest in time and the IMU samples since the previous scan (rules: synchronizer.hpp and
// docs/algorithms/sync_projection.md) and republishes them under the reference stamp.
//
// In:  /lidar/points (PointCloud2), /camera/aligned_depth_to_color/image_raw (Image), /camera/color/camera_info,
//      /leaves/checked (corn_msgs/InstanceArray: the recognition chain's output for a colour frame; depth, camera
//      info and instances of one stamp form a camera frame), /imu/data (Imu).
// Out (reliable), per released reference (header.stamp = the LiDAR stamp in all of them):
//   /fusion/sync/lidar/points    the scan itself (the same message object)
//   /fusion/sync/depth, /fusion/sync/camera_info, /fusion/sync/instances
//                                copies of the paired camera frame's messages, re-stamped; absent with
//                                camera_missing
//   /fusion/sync/imu             the IMU slice as a table (PointCloud2, one row per sample, frame = the IMU's):
//                                time_offset_s (float64: sample stamp - reference stamp), wx wy wz [rad/s],
//                                ax ay az [m/s^2] (float64), ascending
//   /fusion/sync/status          corn_msgs/StageDiagnostics of this frame: level OK or WARN (any flag), message =
//                                the flags ("camera_missing|timeout"), counters flags (SyncFlag bits),
//                                camera_stamp_ns, previous_stamp_ns (absent when missing), imu_samples
// Diagnostics: the synchroniser's and joiner's counters (camera_*, imu_*, reference_*, time_reset, flags).
#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include "corn_msgs/msg/InstanceArray.h"
#include "corn_msgs/msg/StageDiagnostics.h"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "cornfusion/sync/stamp_joiner.hpp"
#include "cornfusion/sync/synchronizer.hpp"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"

namespace cornfusion::sync {

namespace {

using CloudPtr = std::shared_ptr<const sensor_msgs::msg::PointCloud2>;
using ImagePtr = std::shared_ptr<const sensor_msgs::msg::Image>;
using InfoPtr = std::shared_ptr<const sensor_msgs::msg::CameraInfo>;
using InstancesPtr = std::shared_ptr<const corn_msgs::msg::InstanceArray>;
using ImuPtr = std::shared_ptr<const sensor_msgs::msg::Imu>;

/// Depth, camera info and instances of one stamp.
struct CameraParts {
  ImagePtr depth;
  InfoPtr info;
  InstancesPtr instances;
  bool complete() const { return depth && info && instances; }
};

template <typename P>
bool store_once(std::shared_ptr<const P>& slot, std::shared_ptr<const P> part) {
  if (slot) return false;
  slot = std::move(part);
  return true;
}

template <typename M>
M restamped(const M& msg, int64_t stamp_ns) {
  M copy = msg;
  copy.header().stamp(common::from_nanoseconds(stamp_ns));
  return copy;
}

}  // namespace

class FusionSync : public runtime::Component {
 public:
  using Params = SyncParams;
  using Sync = Synchronizer<CloudPtr, CameraParts, ImuPtr>;

  explicit FusionSync(const runtime::ComponentContext& ctx)
      : Component(ctx),
        p_(params<Params>()),
        sync_(p_),
        joiner_(static_cast<std::size_t>(p_.max_partial_camera_frames), to_ns(p_.reset_jump_s)) {
    // Outputs are reliable: a consumer joins a frame's messages by stamp, and one lost message loses the frame.
    const auto out = runtime::Qos::reliable();
    lidar_out_ = publisher<sensor_msgs::msg::PointCloud2>("/fusion/sync/lidar/points", out);
    depth_out_ = publisher<sensor_msgs::msg::Image>("/fusion/sync/depth", out);
    info_out_ = publisher<sensor_msgs::msg::CameraInfo>("/fusion/sync/camera_info", out);
    instances_out_ = publisher<corn_msgs::msg::InstanceArray>("/fusion/sync/instances", out);
    imu_out_ = publisher<sensor_msgs::msg::PointCloud2>("/fusion/sync/imu", out);
    status_out_ = publisher<corn_msgs::msg::StageDiagnostics>("/fusion/sync/status", out);
    const auto sensor = runtime::Qos::sensor_data();

    runtime::Qos deep = sensor;
    deep.depth = 20;
    runtime::Qos imu_qos = sensor;
    imu_qos.depth = 400;  // 2 s at 200 Hz: the IMU must not lose samples while a frame is processed
    subscribe<sensor_msgs::msg::PointCloud2>("/lidar/points", sensor, [this](CloudPtr m) {
      admit(sync_.add_reference(stamp(m->header()), m, now()));
      flush();
    });
    subscribe<sensor_msgs::msg::Image>("/camera/aligned_depth_to_color/image_raw", deep, [this](ImagePtr m) {
      part(stamp(m->header()), [&m](CameraParts& f) { return store_once(f.depth, m); });
    });
    subscribe<sensor_msgs::msg::CameraInfo>("/camera/color/camera_info", deep, [this](InfoPtr m) {
      part(stamp(m->header()), [&m](CameraParts& f) { return store_once(f.info, m); });
    });
    subscribe<corn_msgs::msg::InstanceArray>("/leaves/checked", deep, [this](InstancesPtr m) {
      part(stamp(m->header()), [&m](CameraParts& f) { return store_once(f.instances, m); });
    });
    subscribe<sensor_msgs::msg::Imu>("/imu/data", imu_qos, [this](ImuPtr m) {
      admit(sync_.add_imu(stamp(m->header()), m));
      flush();
    });
    create_timer(p_.timeout_s / 4.0, [this] { flush(); });
  }

 private:
  static int64_t stamp(const std_msgs::msg::Header& h) { return common::to_nanoseconds(h.stamp()); }

  /// Rejections are counted by the synchroniser; a reset is worth a log line.
  void admit(Admission a) {
    if (a == Admission::kReset) logger().warn("time jumped back: synchroniser reset");
  }

  template <typename Store>
  void part(int64_t stamp_ns, Store&& store) {
    if (auto done = joiner_.add(stamp_ns, std::forward<Store>(store))) {
      admit(sync_.add_camera(done->first, std::move(done->second)));
    }
    for (const auto& [name, n] : joiner_.take_counters()) count("camera_part_" + name, n);
    flush();
  }

  void flush() {
    for (auto& f : sync_.poll(now())) publish(f);
    for (const auto& [name, n] : sync_.take_counters()) count(name, n);
  }

  void publish(const Sync::Frame& f) {
    const int64_t t = f.reference_stamp_ns;
    if (f.camera) {
      depth_out_.publish(restamped(*f.camera->depth, t));
      info_out_.publish(restamped(*f.camera->info, t));
      instances_out_.publish(restamped(*f.camera->instances, t));
    }
    imu_out_.publish(imu_table(f));
    corn_msgs::msg::StageDiagnostics s;
    s.header().stamp(common::from_nanoseconds(t));
    s.header().frame_id(f.reference->header().frame_id());
    s.stage(name());
    s.level(f.flags == 0 ? corn_msgs::msg::StageDiagnostics_Constants::OK : corn_msgs::msg::StageDiagnostics_Constants::WARN);
    s.message(flags_to_string(f.flags));
    s.frames_out(++frames_out_);
    auto counter = [&s](const char* n, uint64_t v) {
      corn_msgs::msg::DiagnosticCounter c;
      c.name(n);
      c.value(v);
      s.counters().push_back(c);
    };
    counter("flags", f.flags);
    if (f.camera_stamp_ns) counter("camera_stamp_ns", static_cast<uint64_t>(*f.camera_stamp_ns));
    if (f.previous_reference_stamp_ns) counter("previous_stamp_ns", static_cast<uint64_t>(*f.previous_reference_stamp_ns));
    counter("imu_samples", f.imu.size());
    status_out_.publish(std::move(s));
    lidar_out_.publish(f.reference);
    count("frames_out");
  }

  sensor_msgs::msg::PointCloud2 imu_table(const Sync::Frame& f) const {
    namespace pf = sensor_msgs::msg::PointField_Constants;
    std_msgs::msg::Header h;
    h.stamp(common::from_nanoseconds(f.reference_stamp_ns));
    h.frame_id(f.imu.empty() ? std::string() : f.imu.front()->header().frame_id());
    auto table = common::make_point_cloud2(h,
                                           {{"time_offset_s", pf::FLOAT64},
                                            {"wx", pf::FLOAT64},
                                            {"wy", pf::FLOAT64},
                                            {"wz", pf::FLOAT64},
                                            {"ax", pf::FLOAT64},
                                            {"ay", pf::FLOAT64},
                                            {"az", pf::FLOAT64}},
                                           f.imu.size());
    if (f.imu.empty()) return table;
    common::PointCloud2Writer w(table);
    const common::FieldView* col[7] = {&w.field("time_offset_s"), &w.field("wx"), &w.field("wy"), &w.field("wz"),
                                       &w.field("ax"), &w.field("ay"), &w.field("az")};
    for (std::size_t i = 0; i < f.imu.size(); ++i) {
      const auto& m = *f.imu[i];
      const double v[7] = {1e-9 * static_cast<double>(f.imu_stamps_ns[i] - f.reference_stamp_ns),
                           m.angular_velocity().x(), m.angular_velocity().y(), m.angular_velocity().z(),
                           m.linear_acceleration().x(), m.linear_acceleration().y(), m.linear_acceleration().z()};
      for (int c = 0; c < 7; ++c) w.set(*col[c], i, v[c]);
    }
    return table;
  }

  Params p_;
  Sync sync_;
  StampJoiner<CameraParts> joiner_;
  uint64_t frames_out_ = 0;
  runtime::Publisher<sensor_msgs::msg::PointCloud2> lidar_out_, imu_out_;
  runtime::Publisher<sensor_msgs::msg::Image> depth_out_;
  runtime::Publisher<sensor_msgs::msg::CameraInfo> info_out_;
  runtime::Publisher<corn_msgs::msg::InstanceArray> instances_out_;
  runtime::Publisher<corn_msgs::msg::StageDiagnostics> status_out_;
};

}  // namespace cornfusion::sync

CORNFUSION_REGISTER_COMPONENT(cornfusion::sync::FusionSync)
