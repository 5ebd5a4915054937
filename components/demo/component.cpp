// Demo components: RowScanSource publishes an analytic 16-ring scan of a corn row on
// /lidar/points while "driving" along it; ScanPrinter prints one readable line per frame;
// SensorSummary prints one line per LiDAR sweep about every sensor stream and the simulator's truth.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <opencv2/core.hpp>

#include "cornfusion/common/point_cloud2.hpp"
#include "cornfusion/common/time.hpp"
#include "cornfusion/demo/row_scan.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "corn_msgs/msg/CornFeatures.h"
#include "corn_msgs/msg/GroundTruth.h"
#include "cornfusion/common/image.hpp"
#include "cornfusion/common/message_error.hpp"
#include "sensor_msgs/msg/Image.h"
#include "sensor_msgs/msg/Imu.h"
#include "sensor_msgs/msg/PointCloud2.h"

namespace cornfusion::demo {

struct RowScanSourceParams {
  double rate_hz = 10.0;
  double speed_mps = 0.1;
  double row_spacing_m = 0.6;
  double plant_spacing_m = 0.4;
  int points_per_ring = 900;
  std::string frame_id = "lidar_link";
  static void describe(runtime::ParamBinder<RowScanSourceParams>& p) {
    p.field("rate_hz", &RowScanSourceParams::rate_hz, "scans per second [Hz]").range(0.1, 100.0);
    p.field("speed_mps", &RowScanSourceParams::speed_mps, "robot speed along the row [m/s]").range(0.0, 3.0);
    p.field("row_spacing_m", &RowScanSourceParams::row_spacing_m, "distance between the rows [m]").range(0.2, 2.0);
    p.field("plant_spacing_m", &RowScanSourceParams::plant_spacing_m, "distance between plants [m]").range(0.05, 2.0);
    p.field("points_per_ring", &RowScanSourceParams::points_per_ring, "points per ring and revolution").range(8, 4000);
    p.field("frame_id", &RowScanSourceParams::frame_id, "frame of the published cloud");
  }
};

class RowScanSource : public runtime::Component {
 public:
  using Params = RowScanSourceParams;
  explicit RowScanSource(const runtime::ComponentContext& ctx) : Component(ctx), p_(params<Params>()) {
    scan_.row_spacing_m = p_.row_spacing_m;
    scan_.plant_spacing_m = p_.plant_spacing_m;
    scan_.points_per_ring = p_.points_per_ring;
    pub_ = publisher<sensor_msgs::msg::PointCloud2>("/lidar/points", runtime::Qos::sensor_data());
    create_timer(1.0 / p_.rate_hz, [this] { tick(); });
  }

 private:
  void tick() {
    const double x = p_.speed_mps * frame_ / p_.rate_hz;
    const auto points = scan_row(scan_, x);
    namespace pf = sensor_msgs::msg::PointField_Constants;
    std_msgs::msg::Header h;
    h.stamp(common::from_nanoseconds(now()));
    h.frame_id(p_.frame_id);
    auto msg = std::make_shared<sensor_msgs::msg::PointCloud2>(common::make_point_cloud2(
        h, {{"x", pf::FLOAT32}, {"y", pf::FLOAT32}, {"z", pf::FLOAT32}, {"intensity", pf::FLOAT32},
            {"ring", pf::UINT16}, {"time", pf::FLOAT32}},
        points.size()));
    common::PointCloud2Writer w(*msg);
    const auto& fi = w.field("intensity");
    const auto& fr = w.field("ring");
    const auto& ft = w.field("time");
    for (std::size_t i = 0; i < points.size(); ++i) {
      w.set_xyz(i, points[i].p_lidar_m);
      w.set(fi, i, points[i].intensity);
      w.set(fr, i, points[i].ring);
      w.set(ft, i, 0.0);
    }
    pub_.publish(std::move(msg));
    ++frame_;
    count("frames_out");
  }

  Params p_;
  RowScanParams scan_;
  runtime::Publisher<sensor_msgs::msg::PointCloud2> pub_;
  int64_t frame_ = 0;
};

class ScanPrinter : public runtime::Component {
 public:
  explicit ScanPrinter(const runtime::ComponentContext& ctx) : Component(ctx) {
    subscribe<sensor_msgs::msg::PointCloud2>(
        "/lidar/points", runtime::Qos::sensor_data(), [this](std::shared_ptr<const sensor_msgs::msg::PointCloud2> m) {
          count("frames_in");
          try {
            const common::PointCloud2View view(*m);
            const auto xyz = common::read_xyz(*m);
            std::vector<uint16_t> rings;
            if (const auto* ring = view.find("ring")) {
              for (std::size_t i = 0; i < view.size(); ++i) rings.push_back(static_cast<uint16_t>(view.value(*ring, i)));
            }
            const ScanSummary s = summarize_scan(xyz.points, rings, 0.42);
            std::size_t used_rings = 0;
            for (auto n : s.per_ring) used_rings += n > 0;
            ++frames_;
            std::printf("frame %4lld  t=%.2fs  points %6zu  rings %2zu  stalk points %5zu  nearest stalk ahead: left %.2f m, right %.2f m\n",
                        static_cast<long long>(frames_), common::to_seconds(m->header().stamp()) - first_stamp(*m), s.points,
                        used_rings, s.stalk_points, s.nearest_left_m, s.nearest_right_m);
            std::fflush(stdout);
          } catch (const common::MessageError& e) {
            count(std::string("malformed_") + common::to_string(e.code()));
            logger().warn(std::string("dropped a malformed cloud: ") + e.what());
          }
        });
  }

 private:
  double first_stamp(const sensor_msgs::msg::PointCloud2& m) {
    if (first_ < 0) first_ = common::to_seconds(m.header().stamp());
    return first_;
  }
  int64_t frames_ = 0;
  double first_ = -1.0;
};

/// One readable line per LiDAR sweep about everything the sensors (and the simulator's truth) published since
/// the previous one: what `make run` prints until the pipeline's outputs replace it.
class SensorSummary : public runtime::Component {
 public:
  explicit SensorSummary(const runtime::ComponentContext& ctx) : Component(ctx) {
    const auto sensor = runtime::Qos::sensor_data();
    subscribe<sensor_msgs::msg::Image>("/camera/color/image_raw", sensor,
                                       [this](std::shared_ptr<const sensor_msgs::msg::Image>) { ++color_; });
    subscribe<sensor_msgs::msg::Image>("/camera/aligned_depth_to_color/image_raw", sensor,
                                       [this](std::shared_ptr<const sensor_msgs::msg::Image> m) { on_depth(*m); });
    subscribe<sensor_msgs::msg::Imu>("/imu/data", sensor, [this](std::shared_ptr<const sensor_msgs::msg::Imu> m) {
      ++imu_;
      const auto& w = m->angular_velocity();
      gyro_max_ = std::max(gyro_max_, std::sqrt(w.x() * w.x() + w.y() * w.y() + w.z() * w.z()));
    });
    subscribe<corn_msgs::msg::GroundTruth>("/ground_truth/frame", runtime::Qos::reliable(),
                                           [this](std::shared_ptr<const corn_msgs::msg::GroundTruth> m) { on_truth(*m); });
    subscribe<sensor_msgs::msg::PointCloud2>("/lidar/points", sensor,
                                             [this](std::shared_ptr<const sensor_msgs::msg::PointCloud2> m) { on_lidar(*m); });
    // The pipeline's output, when it runs: the newest frame's ranged leaves and stalks.
    subscribe<corn_msgs::msg::CornFeatures>("/corn/features", sensor,
                                            [this](std::shared_ptr<const corn_msgs::msg::CornFeatures> m) { on_features(*m); });
  }

 private:
  void on_depth(const sensor_msgs::msg::Image& m) {
    ++depth_;
    try {
      const cv::Mat d = common::to_mat(m);
      if (d.type() != CV_16UC1) throw common::MessageError(common::MessageErrorCode::kUnsupportedEncoding, "depth is " + m.encoding() + ", not 16UC1");
      depth_valid_ = static_cast<double>(cv::countNonZero(d)) / static_cast<double>(d.total());
    } catch (const common::MessageError& e) {
      count(std::string("malformed_") + common::to_string(e.code()));
      logger().warn(std::string("dropped a depth image: ") + e.what());
    }
  }
  void on_truth(const corn_msgs::msg::GroundTruth& m) {
    x_m_ = m.robot_pose().position().x();
    site_ = m.site();
    if (m.objects().empty()) return;
    leaves_ = stalks_ = 0;
    nearest_stalk_m_ = -1.0;
    for (const auto& o : m.objects()) {
      if (o.object_class() == 1) ++leaves_;
      if (o.object_class() != 2) continue;
      ++stalks_;
      if (o.visible_pixels() >= 200 && (nearest_stalk_m_ < 0.0 || o.mean_distance_m() < nearest_stalk_m_)) {
        nearest_stalk_m_ = o.mean_distance_m();
      }
    }
  }
  void on_features(const corn_msgs::msg::CornFeatures& m) {
    ++features_frames_;
    feat_leaves_ = static_cast<int>(m.leaves().size());
    feat_stalks_ = static_cast<int>(m.stalks().size());
    feat_nearest_stalk_m_ = -1.0;
    for (const auto& c : m.stalks()) {
      if (feat_nearest_stalk_m_ < 0.0 || c.mean_distance_m() < feat_nearest_stalk_m_) feat_nearest_stalk_m_ = c.mean_distance_m();
    }
  }
  void on_lidar(const sensor_msgs::msg::PointCloud2& m) {
    count("frames_in");
    std::size_t points = 0;
    try {
      points = common::PointCloud2View(m).size();
    } catch (const common::MessageError& e) {
      count(std::string("malformed_") + common::to_string(e.code()));
      logger().warn(std::string("dropped a malformed cloud: ") + e.what());
      return;
    }
    const double t = common::to_seconds(m.header().stamp());
    std::printf("t=%6.2fs  robot x %6.3f m%s | lidar %5zu pts | camera %2d colour %2d depth (%3.0f %% valid) | imu %3d (|w| <= %.3f rad/s)"
                " | truth in view: %2d leaves %2d stalks, nearest stalk %s%s\n",
                t, x_m_, site_ > 0 ? (" site " + std::to_string(site_)).c_str() : "", points, color_, depth_,
                100.0 * depth_valid_, imu_, gyro_max_, leaves_, stalks_,
                nearest_stalk_m_ < 0.0 ? "-" : (std::to_string(nearest_stalk_m_).substr(0, 5) + " m").c_str(),
                features_text().c_str());
    std::fflush(stdout);
    color_ = depth_ = imu_ = 0;
    gyro_max_ = 0.0;
  }

  /// What the pipeline ranged (empty while no /corn/features arrives).
  std::string features_text() const {
    if (features_frames_ == 0) return "";
    char buf[160];
    std::snprintf(buf, sizeof buf, " | ranged: %2d leaves %2d stalks, nearest stalk %s (%d frames)", feat_leaves_,
                  feat_stalks_,
                  feat_nearest_stalk_m_ < 0.0 ? "-" : (std::to_string(feat_nearest_stalk_m_).substr(0, 5) + " m").c_str(),
                  features_frames_);
    return buf;
  }

  int features_frames_ = 0, feat_leaves_ = 0, feat_stalks_ = 0;
  double feat_nearest_stalk_m_ = -1.0;
  int color_ = 0, depth_ = 0, imu_ = 0;
  double depth_valid_ = 0.0, gyro_max_ = 0.0, x_m_ = 0.0, nearest_stalk_m_ = -1.0;
  uint32_t site_ = 0;
  int leaves_ = 0, stalks_ = 0;
};

}  // namespace cornfusion::demo

CORNFUSION_REGISTER_COMPONENT(cornfusion::demo::RowScanSource)
CORNFUSION_REGISTER_COMPONENT(cornfusion::demo::ScanPrinter)
CORNFUSION_REGISTER_COMPONENT(cornfusion::demo::SensorSummary)
