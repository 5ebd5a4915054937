// The corn-field simulator component (DESIGN §6): builds a seeded field and its Embree scene once, then
// drives the robot along the inter-row and publishes what the real sensors would, stamped in sim time:
//   /clock (rosgraph_msgs/Clock, reliable)                       every event instant
//   /camera/color/image_raw (rgb8), /camera/aligned_depth_to_color/image_raw (16UC1 mm),
//   /camera/color/camera_info                                    camera_rate_hz (sensor data QoS)
//   /lidar/points (x, y, z, intensity float32, ring uint16, time float32; stamp = sweep start)
//                                                                lidar_rate_hz, at the sweep's end
//   /imu/data (sensor_msgs/Imu)                                  imu_rate_hz
//   /tf_static (latched)                                         base_link -> lidar / camera optical / imu
//   /ground_truth/instance_image (32SC1), /ground_truth/pose     with every camera frame
//
// Timing: the simulator is the source of sim time, so it cannot run on graph timers (which, with
// use_sim_time, wait for the /clock it publishes itself). It runs its own thread, paced by the wall
// clock (sim seconds = rate_scale x wall seconds) or free-running (as fast as it computes). Nothing is
// subscribed, so this thread is the component's only activity and no callback runs concurrently with it.
// What is published depends only on the parameters (seed included) and sim time, never on wall time:
// same seed -> bit-identical messages.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstring>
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
#include "cornfusion/sim/camera.hpp"
#include "cornfusion/sim/field.hpp"
#include "cornfusion/sim/imu.hpp"
#include "cornfusion/sim/lidar.hpp"
#include "cornfusion/sim/mesh.hpp"
#include "cornfusion/sim/rig.hpp"
#include "cornfusion/sim/scene.hpp"
#include "cornfusion/sim/trajectory.hpp"
#include "rosgraph_msgs/msg/Clock.h"
#include "sensor_msgs/msg/CameraInfo.h"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace cornfusion::sim {

struct FieldSimulatorParams {
  int64_t seed = 1;
  // ---- timing --------------------------------------------------------------------------------------
  bool free_running = false;
  double rate_scale = 1.0;
  double duration_s = 0.0;
  double start_time_s = 0.0;
  double start_delay_s = 0.5;
  double camera_rate_hz = 30.0;
  double lidar_rate_hz = 10.0;
  double imu_rate_hz = 200.0;
  // ---- robot ----------------------------------------------------------------------------------------
  double speed_mps = 0.1;
  double start_x_m = -0.3;
  // ---- field ----------------------------------------------------------------------------------------
  int rows_per_side = 2;
  int plants_per_row = 25;
  double row_spacing_m = 0.6;
  double plant_spacing_m = 0.4;
  // ---- sensors --------------------------------------------------------------------------------------
  int camera_width = 640;
  int camera_height = 480;
  bool camera_shadows = true;
  double lidar_horizontal_resolution_deg = 0.2;
  // ---- output ---------------------------------------------------------------------------------------
  bool publish_ground_truth = true;
  std::string world_frame = "field";
  std::string scenario = "field_row";

  static void describe(runtime::ParamBinder<FieldSimulatorParams>& p) {
    using P = FieldSimulatorParams;
    p.field("seed", &P::seed, "the only source of randomness: field, wobble, sensor noise").min(0);
    p.field("free_running", &P::free_running, "advance sim time as fast as it computes, ignoring wall time");
    p.field("rate_scale", &P::rate_scale, "sim seconds per wall second when not free-running").range(0.01, 100.0);
    p.field("duration_s", &P::duration_s, "stop publishing after this much sim time [s] (0 = never)").range(0.0, 1e6);
    p.field("start_time_s", &P::start_time_s, "sim time (and stamp) of the first instant [s]").range(0.0, 1e9);
    p.field("start_delay_s", &P::start_delay_s, "wall time to wait before the first message, for subscribers to connect [s]")
        .range(0.0, 60.0);
    p.field("camera_rate_hz", &P::camera_rate_hz, "RGB-D frames per sim second (0 = camera off)").range(0.0, 1000.0);
    p.field("lidar_rate_hz", &P::lidar_rate_hz, "LiDAR revolutions per sim second (0 = LiDAR off)").range(0.0, 100.0);
    p.field("imu_rate_hz", &P::imu_rate_hz, "IMU samples per sim second (0 = IMU off)").range(0.0, 10000.0);
    p.field("speed_mps", &P::speed_mps, "robot cruise speed along the inter-row [m/s]").range(0.0, 3.0);
    p.field("start_x_m", &P::start_x_m, "world x of base_link at the start [m] (plants start at x = 0)").range(-100.0, 1000.0);
    p.field("rows_per_side", &P::rows_per_side, "corn rows on each side of the robot's inter-row").range(1, 20);
    p.field("plants_per_row", &P::plants_per_row, "plants in every row").range(1, 10000);
    p.field("row_spacing_m", &P::row_spacing_m, "distance between neighbouring rows [m]").range(0.1, 3.0);
    p.field("plant_spacing_m", &P::plant_spacing_m, "nominal distance between plants of a row [m]").range(0.1, 3.0);
    p.field("camera_width", &P::camera_width, "colour / aligned depth image width [px] (D435: 640)").range(8, 4096);
    p.field("camera_height", &P::camera_height, "colour / aligned depth image height [px] (D435: 480)").range(8, 4096);
    p.field("camera_shadows", &P::camera_shadows, "cast shadow rays for the colour image (doubles the camera's rays)");
    p.field("lidar_horizontal_resolution_deg", &P::lidar_horizontal_resolution_deg,
            "azimuth step of the LiDAR columns [deg]; must divide 360").range(0.05, 10.0);
    p.field("publish_ground_truth", &P::publish_ground_truth, "publish /ground_truth/instance_image and /ground_truth/pose");
    p.field("world_frame", &P::world_frame, "frame id of the true robot pose");
    p.field("scenario", &P::scenario, "scenario name written into the ground truth");
  }
};

namespace {

/// splitmix64: independent, well-mixed seeds for the simulator's random streams from one seed.
uint64_t derive_seed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

constexpr int64_t kNever = std::numeric_limits<int64_t>::max();
constexpr double kPi = 3.14159265358979323846;

/// Instant of event k of a stream at `rate_hz` [ns since the sim start]; kNever for a stream that is off.
int64_t event_ns(int64_t k, double rate_hz) {
  if (rate_hz <= 0.0) return kNever;
  return static_cast<int64_t>(std::llround(static_cast<double>(k) * 1e9 / rate_hz));
}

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

/// A 32SC1 image (common::from_mat covers the pipeline's encodings, not this ground-truth one).
sensor_msgs::msg::Image instance_image(const cv::Mat& ids, const std_msgs::msg::Header& header) {
  sensor_msgs::msg::Image m;
  m.header(header);
  m.height(static_cast<uint32_t>(ids.rows));
  m.width(static_cast<uint32_t>(ids.cols));
  m.encoding("32SC1");
  m.is_bigendian(0);
  m.step(static_cast<uint32_t>(ids.cols) * 4u);
  m.data().resize(static_cast<std::size_t>(ids.rows) * static_cast<std::size_t>(ids.cols) * 4u);
  for (int r = 0; r < ids.rows; ++r) {
    std::memcpy(m.data().data() + static_cast<std::size_t>(r) * m.step(), ids.ptr<int32_t>(r), m.step());
  }
  return m;
}

}  // namespace

class FieldSimulator : public runtime::Component {
 public:
  using Params = FieldSimulatorParams;

  explicit FieldSimulator(const runtime::ComponentContext& ctx) : Component(ctx), p_(params<Params>()) {
    const auto seed = static_cast<uint64_t>(p_.seed);

    FieldParams fp;
    fp.seed = derive_seed(seed, 0);
    fp.rows_per_side = p_.rows_per_side;
    fp.plants_per_row = p_.plants_per_row;
    fp.row_spacing_m = p_.row_spacing_m;
    fp.plant_spacing_m = p_.plant_spacing_m;
    field_ = generate_field(fp);
    EmbreeSceneOptions so;
    so.build_threads = 1;
    scene_ = std::make_unique<EmbreeScene>(mesh_field(field_), so);

    extrinsics_ = make_extrinsics(RigParams{});

    TrajectoryParams tp;
    tp.speed_mps = p_.speed_mps;
    tp.start_x_m = p_.start_x_m;
    tp.seed = derive_seed(seed, 1);
    trajectory_ = std::make_unique<Trajectory>(tp);

    if (p_.camera_rate_hz > 0.0) {
      CameraParams cp;
      cp.width = p_.camera_width;
      cp.height = p_.camera_height;
      camera_ = std::make_unique<RgbdCamera>(cp);
    }
    camera_rng_.seed(derive_seed(seed, 2));
    if (p_.lidar_rate_hz > 0.0) {
      LidarParams lp;
      lp.rotation_rate_hz = p_.lidar_rate_hz;
      lp.horizontal_resolution_deg = p_.lidar_horizontal_resolution_deg;
      lidar_ = std::make_unique<SpinningLidar>(lp);
    }
    lidar_rng_.seed(derive_seed(seed, 3));
    if (p_.imu_rate_hz > 0.0) {
      ImuParams ip;
      ip.rate_hz = p_.imu_rate_hz;
      imu_ = std::make_unique<ImuModel>(ip, extrinsics_.T_base_imu, derive_seed(seed, 4));
    }
    std::mt19937_64 light_rng(derive_seed(seed, 5));
    light_phase_rad_ = std::uniform_real_distribution<double>(0.0, 2.0 * kPi)(light_rng);
    cloud_phase_rad_ = std::uniform_real_distribution<double>(0.0, 2.0 * kPi)(light_rng);

    start_ns_ = static_cast<int64_t>(std::llround(p_.start_time_s * 1e9));
    duration_ns_ = p_.duration_s > 0.0 ? static_cast<int64_t>(std::llround(p_.duration_s * 1e9)) : kNever;

    const auto sensor = runtime::Qos::sensor_data();
    clock_pub_ = publisher<rosgraph_msgs::msg::Clock>("/clock", runtime::Qos::reliable());
    tf_static_pub_ = publisher<tf2_msgs::msg::TFMessage>("/tf_static", runtime::Qos::latched());
    if (camera_) {
      color_pub_ = publisher<sensor_msgs::msg::Image>("/camera/color/image_raw", sensor);
      depth_pub_ = publisher<sensor_msgs::msg::Image>("/camera/aligned_depth_to_color/image_raw", sensor);
      info_pub_ = publisher<sensor_msgs::msg::CameraInfo>("/camera/color/camera_info", sensor);
    }
    if (lidar_) lidar_pub_ = publisher<sensor_msgs::msg::PointCloud2>("/lidar/points", sensor);
    if (imu_) imu_pub_ = publisher<sensor_msgs::msg::Imu>("/imu/data", sensor);
    if (p_.publish_ground_truth) {
      if (camera_) gt_instance_pub_ = publisher<sensor_msgs::msg::Image>("/ground_truth/instance_image", sensor);
      gt_pose_pub_ = publisher<corn_msgs::msg::GroundTruth>("/ground_truth/pose", runtime::Qos::reliable());
    }

    logger().info("field: " + std::to_string(field_.plants.size()) + " plants, " +
                  std::to_string(scene_->triangle_count()) + " triangles; " +
                  (p_.free_running ? std::string("free-running") : "x" + std::to_string(p_.rate_scale) + " real time"));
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
        const int64_t t_imu = imu_ ? event_ns(imu_k_, p_.imu_rate_hz) : kNever;
        const int64_t t_lidar = lidar_ ? event_ns(lidar_k_ + 1, p_.lidar_rate_hz) : kNever;  // a sweep's end
        const int64_t t_camera = camera_ ? event_ns(camera_k_, p_.camera_rate_hz) : kNever;
        const int64_t t = std::min({t_imu, t_lidar, t_camera});
        if (t == kNever || t > duration_ns_) break;
        if (!p_.free_running) {
          const auto due = wall0 + std::chrono::nanoseconds(
                                       static_cast<int64_t>(static_cast<double>(t) / p_.rate_scale));
          if (!sleep_until(due)) return;
        }
        if (t > last_clock_ns) {
          rosgraph_msgs::msg::Clock c;
          c.clock(common::from_nanoseconds(start_ns_ + t));
          clock_pub_.publish(std::move(c));
          last_clock_ns = t;
        }
        if (t == t_imu) timed("imu_us", [&] { step_imu(t); });
        if (t == t_lidar) timed("lidar_us", [&] { step_lidar(); });
        if (t == t_camera) timed("camera_us", [&] { step_camera(t); });
      }
      count("finished");
      const auto c = counters();
      const auto ms = [&c](const char* k) { return std::to_string(c.count(k) ? c.at(k) / 1000 : 0) + " ms"; };
      logger().info("simulation finished at sim time " + std::to_string(static_cast<double>(last_clock_ns) * 1e-9) +
                    " s; wall time spent: camera " + ms("camera_us") + ", lidar " + ms("lidar_us") + ", imu " + ms("imu_us"));
    } catch (const std::exception& e) {
      count("errors");
      logger().error(std::string("simulator stopped: ") + e.what());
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
    const auto h = make_header(start_ns_, kBaseFrame);
    tf2_msgs::msg::TFMessage m;
    m.transforms().push_back(to_transform(h, kLidarFrame, extrinsics_.T_base_lidar));
    m.transforms().push_back(to_transform(h, kCameraColorOpticalFrame, extrinsics_.T_base_camera_optical));
    m.transforms().push_back(to_transform(h, kImuFrame, extrinsics_.T_base_imu));
    tf_static_pub_.publish(std::move(m));
  }

  void step_imu(int64_t t) {
    const double t_s = static_cast<double>(t) * 1e-9;
    const ImuSample s = imu_->measure(*trajectory_, t_s);
    sensor_msgs::msg::Imu m;
    m.header(make_header(start_ns_ + t, kImuFrame));
    m.orientation().w(1.0);
    m.orientation_covariance()[0] = -1.0;  // REP-145: no orientation estimate
    m.angular_velocity(to_vector3(s.angular_velocity_radps));
    m.linear_acceleration(to_vector3(s.linear_acceleration_mps2));
    const ImuParams& ip = imu_->params();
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
    const int64_t t0 = event_ns(lidar_k_, p_.lidar_rate_hz);
    const int64_t t1 = event_ns(lidar_k_ + 1, p_.lidar_rate_hz);
    const Eigen::Isometry3d T0 = trajectory_->T_world_base(static_cast<double>(t0) * 1e-9) * extrinsics_.T_base_lidar;
    const Eigen::Isometry3d T1 = trajectory_->T_world_base(static_cast<double>(t1) * 1e-9) * extrinsics_.T_base_lidar;
    const LidarScan scan = lidar_->scan(*scene_, T0, T1, lidar_rng_);
    namespace pf = sensor_msgs::msg::PointField_Constants;
    auto msg = std::make_shared<sensor_msgs::msg::PointCloud2>(common::make_point_cloud2(
        make_header(start_ns_ + t0, kLidarFrame),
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
    ++lidar_k_;
    count("lidar_out");
  }

  /// Lighting at sim time t: slow exposure drift and clouds passing over the sun, seeded phases.
  Illumination illumination(double t_s) const {
    Illumination light;
    light.cast_shadows = p_.camera_shadows;
    light.exposure = 1.0 + 0.08 * std::sin(2.0 * kPi * t_s / 23.0 + light_phase_rad_);
    const double cloud = std::max(0.0, std::sin(2.0 * kPi * t_s / 41.0 + cloud_phase_rad_));
    light.sun_irradiance = 1.0 - 0.6 * cloud * cloud;
    return light;
  }

  void step_camera(int64_t t) {
    const double t_s = static_cast<double>(t) * 1e-9;
    const Eigen::Isometry3d T_world_base = trajectory_->T_world_base(t_s);
    const RgbdFrame f =
        camera_->render(*scene_, T_world_base * extrinsics_.T_base_camera_optical, illumination(t_s), camera_rng_);
    const auto h = make_header(start_ns_ + t, kCameraColorOpticalFrame);
    color_pub_.publish(common::from_mat(f.rgb8, "rgb8", h));
    depth_pub_.publish(common::from_mat(f.depth_mm, "16UC1", h));
    const PinholeIntrinsics& k = camera_->intrinsics();
    common::CameraIntrinsics ci;
    ci.width = static_cast<uint32_t>(k.width);
    ci.height = static_cast<uint32_t>(k.height);
    ci.fx_px = k.fx_px;
    ci.fy_px = k.fy_px;
    ci.cx_px = k.cx_px;
    ci.cy_px = k.cy_px;
    ci.distortion_model = "plumb_bob";
    ci.distortion.assign(5, 0.0);
    info_pub_.publish(common::to_camera_info(ci, h));
    if (p_.publish_ground_truth) {
      gt_instance_pub_.publish(instance_image(f.instance_id, h));
      corn_msgs::msg::GroundTruth gt;
      gt.header(make_header(start_ns_ + t, p_.world_frame));
      gt.robot_pose(to_pose(T_world_base));
      gt.scenario(p_.scenario);
      gt.site(0);
      gt_pose_pub_.publish(std::move(gt));  // per-object truth (objects) not filled yet
    }
    ++camera_k_;
    count("frames_out");
  }

  Params p_;
  Field field_;
  std::unique_ptr<EmbreeScene> scene_;
  Extrinsics extrinsics_;
  std::unique_ptr<Trajectory> trajectory_;
  std::unique_ptr<RgbdCamera> camera_;
  std::unique_ptr<SpinningLidar> lidar_;
  std::unique_ptr<ImuModel> imu_;
  std::mt19937_64 camera_rng_;
  std::mt19937_64 lidar_rng_;
  double light_phase_rad_ = 0.0;
  double cloud_phase_rad_ = 0.0;
  int64_t start_ns_ = 0;
  int64_t duration_ns_ = kNever;
  int64_t imu_k_ = 0;
  int64_t lidar_k_ = 0;
  int64_t camera_k_ = 0;

  runtime::Publisher<rosgraph_msgs::msg::Clock> clock_pub_;
  runtime::Publisher<tf2_msgs::msg::TFMessage> tf_static_pub_;
  runtime::Publisher<sensor_msgs::msg::Image> color_pub_, depth_pub_, gt_instance_pub_;
  runtime::Publisher<sensor_msgs::msg::CameraInfo> info_pub_;
  runtime::Publisher<sensor_msgs::msg::PointCloud2> lidar_pub_;
  runtime::Publisher<sensor_msgs::msg::Imu> imu_pub_;
  runtime::Publisher<corn_msgs::msg::GroundTruth> gt_pose_pub_;

  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;  // last: started when everything above exists
};

}  // namespace cornfusion::sim

CORNFUSION_REGISTER_COMPONENT(cornfusion::sim::FieldSimulator)
