// The corn-field simulator component (DESIGN §6): a Simulation (simulation.hpp: the scenario's field, scene,
// rig, motion and sensors) stepped in sim time, publishing what the real sensors would:
//   /clock (rosgraph_msgs/Clock, reliable)                       every event instant
//   /camera/color/image_raw (rgb8), /camera/aligned_depth_to_color/image_raw (16UC1 mm),
//   /camera/color/camera_info                                    camera_rate_hz (sensor data QoS)
//   /lidar/points (x, y, z, intensity float32, ring uint16, time float32; stamp = sweep start)
//                                                                lidar_rate_hz, at the sweep's end
//   /imu/data (sensor_msgs/Imu)                                  imu_rate_hz
//   /tf_static (latched)                                         base_link -> lidar / camera optical / imu
//   /ground_truth/instance_image (32SC1, aligned to colour and depth), /ground_truth/class_image (mono8:
//   0 soil / nothing, 1 leaf, 2 stalk = corn_msgs ObjectClass), /ground_truth/depth (32FC1, noise-free
//   optical-axis depth [m], 0 = nothing), /ground_truth/frame (corn_msgs/GroundTruth: true pose, scenario
//   site / step, per-object truth)                               with every camera frame
//   /ground_truth/lidar_labels (PointCloud2: instance_id uint32, object_class uint8, range_true float32, one
//   per /lidar/points point, same order and stamp)               with every sweep
//
// Timing: the simulator is the source of sim time, so it cannot run on graph timers (which, with
// use_sim_time, wait for the /clock it publishes itself). It runs its own thread, paced by the wall
// clock (sim seconds = rate_scale x wall seconds) or free-running (as fast as it computes). Free-running with
// lockstep_topic set, it waits after each camera frame until a consumer acknowledges that frame's stamp (a
// std_msgs/Header on that topic), so a slower graph drops nothing (back-pressure); a missing acknowledgement
// times out after lockstep_timeout_s (counted). The acknowledgement callback only stores the stamp and wakes
// the thread. Counter scenario_end_ms: the sim time at which the run ends (0 = never), for progress displays.
// What is published depends only on the parameters (seed included) and sim time, never on wall time:
// same seed -> bit-identical messages.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "corn_msgs/msg/GroundTruth.h"
#include "cornfusion/common/camera_info.hpp"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "cornfusion/sim/camera_intrinsics.hpp"
#include "cornfusion/sim/scene.hpp"
#include "cornfusion/sim/simulation.hpp"
#include "rosgraph_msgs/msg/Clock.h"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"
#include "std_msgs/msg/Header.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace cornfusion::sim {

namespace {

constexpr int64_t kNever = Simulation::kNever;

geometry_msgs::msg::Quaternion to_msg(const Eigen::Quaterniond& q) {
  geometry_msgs::msg::Quaternion m;
  m.x(q.x());
  m.y(q.y());
  m.z(q.z());
  m.w(q.w());
  return m;
}

geometry_msgs::msg::Vector3 to_vector3(const Eigen::Vector3d& v) {
  geometry_msgs::msg::Vector3 m;
  m.x(v.x());
  m.y(v.y());
  m.z(v.z());
  return m;
}

geometry_msgs::msg::Pose to_pose(const Eigen::Isometry3d& T) {
  geometry_msgs::msg::Pose m;
  m.position().x(T.translation().x());
  m.position().y(T.translation().y());
  m.position().z(T.translation().z());
  m.orientation(to_msg(Eigen::Quaterniond(T.rotation()).normalized()));
  return m;
}

geometry_msgs::msg::TransformStamped to_transform(const std_msgs::msg::Header& header, const std::string& child,
                                                  const Eigen::Isometry3d& T) {
  geometry_msgs::msg::TransformStamped m;
  m.header(header);
  m.child_frame_id(child);
  m.transform().translation(to_vector3(T.translation()));
  m.transform().rotation(to_msg(Eigen::Quaterniond(T.rotation()).normalized()));
  return m;
}

std_msgs::msg::Header make_header(int64_t stamp_ns, const std::string& frame) {
  std_msgs::msg::Header h;
  h.stamp(common::from_nanoseconds(stamp_ns));
  h.frame_id(frame);
  return h;
}


geometry_msgs::msg::Point to_point(const Eigen::Vector3d& p) {
  geometry_msgs::msg::Point m;
  m.x(p.x());
  m.y(p.y());
  m.z(p.z());
  return m;
}

corn_msgs::msg::GroundTruthObject to_msg(const ObjectTruth& t, double alpha_m) {
  corn_msgs::msg::GroundTruthObject m;
  m.instance_id(t.instance_id);
  m.object_class(t.object_class);
  m.plant_id(t.plant_id);
  m.visible_pixels(t.visible_pixels);
  const ranging::ObjectRange& r = t.range;
  m.mean_distance_m(r.mean_forward_distance_m);
  m.centroid(to_point(r.centroid_base_link_m));
  corn_msgs::msg::HullFeatures& h = m.hull();
  h.left(to_point(r.left.point_base_link_m));
  h.right(to_point(r.right.point_base_link_m));
  h.top(to_point(r.top.point_base_link_m));
  h.bottom(to_point(r.bottom.point_base_link_m));
  h.left_distance_m(r.left.depth_m);
  h.right_distance_m(r.right.depth_m);
  h.top_distance_m(r.top.depth_m);
  h.bottom_distance_m(r.bottom.depth_m);
  for (const Eigen::Vector2d& uv : ranging::largest_outer_ring_plane_m(r)) {
    geometry_msgs::msg::Point32 q;
    q.x(static_cast<float>(uv.x()));
    q.y(static_cast<float>(uv.y()));
    q.z(0.0f);
    h.hull().push_back(q);
  }
  h.alpha(alpha_m);
  return m;
}

}  // namespace

class FieldSimulator : public runtime::Component {
 public:
  using Params = SimulationParams;

  explicit FieldSimulator(const runtime::ComponentContext& ctx)
      : Component(ctx), p_(params<Params>()), sim_(std::make_unique<Simulation>(p_)) {
    start_ns_ = static_cast<int64_t>(std::llround(p_.start_time_s * 1e9));
    end_ns_ = sim_->end_ns();

    const auto sensor = runtime::Qos::sensor_data();
    clock_pub_ = publisher<rosgraph_msgs::msg::Clock>("/clock", runtime::Qos::reliable());
    tf_static_pub_ = publisher<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched());
    if (sim_->camera()) {
      color_pub_ = publisher<sensor_msgs::msg::Image>("/camera/color/image_raw", sensor);
      depth_pub_ = publisher<sensor_msgs::msg::Image>("/camera/aligned_depth_to_color/image_raw", sensor);
      info_pub_ = publisher<sensor_msgs::msg::CameraInfo>("/camera/color/camera_info", sensor);
    }
    if (sim_->lidar()) lidar_pub_ = publisher<sensor_msgs::msg::PointCloud2>("/lidar/points", sensor);
    if (sim_->imu_model()) imu_pub_ = publisher<sensor_msgs::msg::Imu>("/imu/data", sensor);
    if (p_.publish_ground_truth) {
      if (sim_->camera()) {
        gt_instance_pub_ = publisher<sensor_msgs::msg::Image>("/ground_truth/instance_image", sensor);
        gt_class_pub_ = publisher<sensor_msgs::msg::Image>("/ground_truth/class_image", sensor);
        gt_depth_pub_ = publisher<sensor_msgs::msg::Image>("/ground_truth/depth", sensor);
        gt_frame_pub_ = publisher<corn_msgs::msg::GroundTruth>("/ground_truth/frame", runtime::Qos::reliable());
      }
      if (sim_->lidar()) gt_lidar_pub_ = publisher<sensor_msgs::msg::PointCloud2>("/ground_truth/lidar_labels", sensor);
    }

    logger().info("scenario " + p_.scenario + ": " + std::to_string(sim_->field().plants.size()) + " plants, " +
                  std::to_string(sim_->scene().triangle_count()) + " triangles; " +
                  (p_.free_running ? std::string("free-running") : "x" + std::to_string(p_.rate_scale) + " real time") +
                  (end_ns_ == kNever ? std::string(", no end") : ", ends at sim time " + std::to_string(static_cast<double>(end_ns_) * 1e-9) + " s"));
    if (end_ns_ != kNever) count("scenario_end_ms", static_cast<uint64_t>(std::max<int64_t>(end_ns_, 0) / 1000000));
    if (!p_.lockstep_topic.empty()) {
      if (!p_.free_running) throw std::invalid_argument("lockstep_topic needs free_running: true");
      runtime::Qos q = runtime::Qos::reliable();
      q.depth = 100;
      subscribe<std_msgs::msg::Header>(p_.lockstep_topic, q, [this](std::shared_ptr<const std_msgs::msg::Header> m) {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          acked_ns_ = std::max(acked_ns_, common::to_nanoseconds(m->stamp()));
        }
        cv_.notify_all();
      });
    }
    thread_ = std::thread([this] { run(); });
  }

  ~FieldSimulator() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

  FieldSimulator(const FieldSimulator&) = delete;
  FieldSimulator& operator=(const FieldSimulator&) = delete;

 private:
  /// Sleeps until the steady-clock instant `t`; false if the component is being destroyed.
  bool sleep_until(std::chrono::steady_clock::time_point t) {
    std::unique_lock<std::mutex> lock(mutex_);
    return !cv_.wait_until(lock, t, [this] { return stop_; });
  }
  bool stopping() {
    std::lock_guard<std::mutex> lock(mutex_);
    return stop_;
  }
  /// Lockstep: waits until the frame stamped `stamp_ns` is acknowledged; false if the component is being destroyed.
  bool wait_for_ack(int64_t stamp_ns) {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::nanoseconds(static_cast<int64_t>(p_.lockstep_timeout_s * 1e9));
    const bool acked = cv_.wait_until(lock, deadline, [&] { return stop_ || acked_ns_ >= stamp_ns; });
    if (stop_) return false;
    if (!acked) {
      lock.unlock();
      count("lockstep_timeouts");
      logger().warn("no acknowledgement of frame " + std::to_string(stamp_ns) + " ns on " + p_.lockstep_topic +
                    " within " + std::to_string(p_.lockstep_timeout_s) + " s; going on");
    }
    return true;
  }

  void run() {
    try {
      if (!sleep_until(std::chrono::steady_clock::now() +
                       std::chrono::nanoseconds(static_cast<int64_t>(p_.start_delay_s * 1e9)))) {
        return;
      }
      publish_tf_static();
      const auto wall0 = std::chrono::steady_clock::now();
      int64_t last_clock_ns = -1;
      for (;;) {
        if (stopping()) return;
        const int64_t t_imu = sim_->imu_time_ns(imu_k_);
        const int64_t t_lidar = sim_->lidar_start_ns(lidar_k_ + 1);  // a sweep is published at its end
        const int64_t t_camera = sim_->camera_time_ns(camera_k_);
        const int64_t t = std::min({t_imu, t_lidar, t_camera});
        if (t == kNever || t > end_ns_) break;
        if (!p_.free_running) {
          const auto due = wall0 + std::chrono::nanoseconds(static_cast<int64_t>(static_cast<double>(t) / p_.rate_scale));
          if (!sleep_until(due)) return;
        }
        if (t > last_clock_ns) {
          rosgraph_msgs::msg::Clock c;
          c.clock(common::from_nanoseconds(start_ns_ + t));
          clock_pub_.publish(std::move(c));
          last_clock_ns = t;
        }
        if (t == t_imu) timed("imu_us", [&] { step_imu(); });
        if (t == t_lidar) timed("lidar_us", [&] { step_lidar(); });
        if (t == t_camera) {
          timed("camera_us", [&] { step_camera(); });
          if (!p_.lockstep_topic.empty() && !wait_for_ack(start_ns_ + t)) return;
        }
      }
      count("finished");
      const auto c = counters();
      const auto ms = [&c](const char* k) { return std::to_string(c.count(k) ? c.at(k) / 1000 : 0) + " ms"; };
      logger().info("simulation finished at sim time " + std::to_string(static_cast<double>(last_clock_ns) * 1e-9) +
                    " s; wall time spent: camera " + ms("camera_us") + ", lidar " + ms("lidar_us") + ", imu " + ms("imu_us"));
      if (p_.exit_at_end) request_process_exit(0);
    } catch (const std::exception& e) {
      count("errors");
      logger().error(std::string("simulator stopped: ") + e.what());
      if (p_.exit_at_end) request_process_exit(1);
    }
  }

  /// Runs `fn` and adds its wall time in microseconds to the counter `counter` (per-sensor cost).
  template <typename F>
  void timed(const char* counter, F&& fn) {
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    count(counter, static_cast<uint64_t>(
                       std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count()));
  }

  void publish_tf_static() {
    const Extrinsics& x = sim_->published_extrinsics();
    const auto h = make_header(start_ns_, kBaseFrame);
    tf2_msgs::msg::TFMessage m;
    m.transforms().push_back(to_transform(h, kLidarFrame, x.T_base_lidar));
    m.transforms().push_back(to_transform(h, kCameraColorOpticalFrame, x.T_base_camera_optical));
    m.transforms().push_back(to_transform(h, kImuFrame, x.T_base_imu));
    tf_static_pub_.publish(std::move(m));
  }

  void step_imu() {
    const int64_t t = sim_->imu_time_ns(imu_k_);
    const ImuSample s = sim_->imu_sample(imu_k_);
    sensor_msgs::msg::Imu m;
    m.header(make_header(start_ns_ + t, kImuFrame));
    m.orientation().w(1.0);
    m.orientation_covariance()[0] = -1.0;  // REP-145: no orientation estimate
    m.angular_velocity(to_vector3(s.angular_velocity_radps));
    m.linear_acceleration(to_vector3(s.linear_acceleration_mps2));
    const ImuParams& ip = sim_->imu_model()->params();
    const double gyro_var = ip.gyro_noise_density_radps_rthz * ip.gyro_noise_density_radps_rthz * ip.rate_hz;
    const double accel_var = ip.accel_noise_density_mps2_rthz * ip.accel_noise_density_mps2_rthz * ip.rate_hz;
    for (int i = 0; i < 3; ++i) {
      m.angular_velocity_covariance()[static_cast<std::size_t>(4 * i)] = gyro_var;
      m.linear_acceleration_covariance()[static_cast<std::size_t>(4 * i)] = accel_var;
    }
    imu_pub_.publish(std::move(m));
    ++imu_k_;
    count("imu_out");
  }

  void step_lidar() {
    const LidarSweep sweep = sim_->lidar_sweep(lidar_k_);
    const LidarScan& scan = sweep.scan;
    namespace pf = sensor_msgs::msg::PointField_Constants;
    const auto header = make_header(start_ns_ + sweep.t_start_ns, kLidarFrame);
    auto msg = std::make_shared<sensor_msgs::msg::PointCloud2>(common::make_point_cloud2(
        header,
        {{"x", pf::FLOAT32}, {"y", pf::FLOAT32}, {"z", pf::FLOAT32}, {"intensity", pf::FLOAT32},
         {"ring", pf::UINT16}, {"time", pf::FLOAT32}},
        scan.size()));
    common::PointCloud2Writer w(*msg);
    const auto& fi = w.field("intensity");
    const auto& fr = w.field("ring");
    const auto& ft = w.field("time");
    for (std::size_t i = 0; i < scan.size(); ++i) {
      w.set_xyz(i, Eigen::Vector3f(scan.x_m[i], scan.y_m[i], scan.z_m[i]));
      w.set(fi, i, static_cast<double>(scan.intensity[i]));
      w.set(fr, i, scan.ring[i]);
      w.set(ft, i, static_cast<double>(scan.time_s[i]));
    }
    lidar_pub_.publish(std::move(msg));
    if (p_.publish_ground_truth) {
      auto labels = std::make_shared<sensor_msgs::msg::PointCloud2>(common::make_point_cloud2(
          header, {{"instance_id", pf::UINT32}, {"object_class", pf::UINT8}, {"range_true", pf::FLOAT32}}, scan.size()));
      common::PointCloud2Writer lw(*labels);
      const auto& li = lw.field("instance_id");
      const auto& lc = lw.field("object_class");
      const auto& lr = lw.field("range_true");
      for (std::size_t i = 0; i < scan.size(); ++i) {
        const uint32_t id = scan.instance_id[i];
        lw.set(li, i, id);
        lw.set(lc, i, sim_->instance_class(id));
        lw.set(lr, i, static_cast<double>(scan.range_true_m[i]));
      }
      gt_lidar_pub_.publish(std::move(labels));
    }
    ++lidar_k_;
    count("lidar_out");
  }

  void step_camera() {
    const CameraShot shot = sim_->camera_frame(camera_k_);
    const RgbdFrame& f = shot.frame;
    const auto h = make_header(start_ns_ + shot.t_ns, kCameraColorOpticalFrame);
    color_pub_.publish(common::from_mat(f.rgb8, "rgb8", h));
    depth_pub_.publish(common::from_mat(f.depth_mm, "16UC1", h));
    common::CameraIntrinsics ci = to_camera_intrinsics(sim_->camera()->intrinsics());
    ci.distortion_model = "plumb_bob";
    ci.distortion.assign(5, 0.0);
    info_pub_.publish(common::to_camera_info(ci, h));
    if (p_.publish_ground_truth) {
      gt_instance_pub_.publish(common::from_mat(f.instance_id, "32SC1", h));
      gt_class_pub_.publish(common::from_mat(f.object_class, "mono8", h));
      gt_depth_pub_.publish(common::from_mat(f.true_depth_m, "32FC1", h));
      corn_msgs::msg::GroundTruth gt;
      gt.header(make_header(start_ns_ + shot.t_ns, p_.world_frame));
      gt.robot_pose(to_pose(shot.T_world_base));
      gt.scenario(p_.scenario);
      gt.site(shot.state.site);
      gt.step(shot.state.step);
      gt.subject_instance_id(sim_->subject_instance_id(shot.state));
      // Per-object truth costs ~10-50 ms a frame: only for someone who reads it.
      if (p_.truth_every_n_frames > 0 && camera_k_ % p_.truth_every_n_frames == 0 &&
          gt_frame_pub_.subscription_count() > 0) {
        for (const ObjectTruth& t : sim_->object_truth(shot)) gt.objects().push_back(to_msg(t, p_.truth_alpha_m));
      }
      gt_frame_pub_.publish(std::move(gt));
    }
    ++camera_k_;
    count("frames_out");
  }

  Params p_;
  std::unique_ptr<Simulation> sim_;
  int64_t start_ns_ = 0;
  int64_t end_ns_ = kNever;
  int64_t imu_k_ = 0;
  int64_t lidar_k_ = 0;
  int64_t camera_k_ = 0;

  runtime::Publisher<rosgraph_msgs::msg::Clock> clock_pub_;
  runtime::Publisher<tf2_msgs::msg::TFMessage> tf_static_pub_;
  runtime::Publisher<sensor_msgs::msg::Image> color_pub_, depth_pub_, gt_instance_pub_, gt_depth_pub_, gt_class_pub_;
  runtime::Publisher<sensor_msgs::msg::CameraInfo> info_pub_;
  runtime::Publisher<sensor_msgs::msg::PointCloud2> lidar_pub_, gt_lidar_pub_;
  runtime::Publisher<sensor_msgs::msg::Imu> imu_pub_;
  runtime::Publisher<corn_msgs::msg::GroundTruth> gt_frame_pub_;

  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  int64_t acked_ns_ = std::numeric_limits<int64_t>::min();  ///< newest acknowledged frame stamp (lockstep)
  std::thread thread_;  // last: started when everything above exists
};

}  // namespace cornfusion::sim

CORNFUSION_REGISTER_COMPONENT(cornfusion::sim::FieldSimulator)
