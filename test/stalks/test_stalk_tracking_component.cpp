// The StalkTracking component (loaded by class name, container without DDS): a source publishes /tf_static, the
// StalkArray frames a robot driving along a row would see (stalk centres in the camera optical frame, computed
// from known plant positions and the robot's known poses) and the MotionEstimate of each frame (base_link_motion =
// T_prev_curr of those poses); a sink receives /stalks/tracks and /stalks/rows. Each plant keeps one track id
// over the whole drive, also one that was hidden for some frames, also with a drifting odometry (corrected against
// the stalks); without odometry the same drive gives new ids
// (the control: the robot moves 10 cm a frame, more than the 8 cm gate); the row lines give the robot's known
// lateral offset and heading; missing odometry and extrinsics are counted and the stage goes on.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "corn_msgs/msg/MotionEstimate.h"
#include "corn_msgs/msg/RowLines.h"
#include "corn_msgs/msg/StalkArray.h"
#include "corn_msgs/msg/StalkTracks.h"
#include "cornfusion/common/time.hpp"
#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "tf2_msgs/msg/TFMessage.h"

namespace {

using cornfusion::runtime::ComponentContext;
using cornfusion::runtime::ComponentOptions;
using cornfusion::runtime::Container;
using cornfusion::runtime::ContainerOptions;
using cornfusion::runtime::ParamValues;
using cornfusion::runtime::Publisher;
using cornfusion::runtime::Qos;
namespace cc = cornfusion::common;
namespace tc = corn_msgs::msg::StalkTracks_Constants;

constexpr const char* kClass = "cornfusion::stalks::StalkTracking";
constexpr const char* kOptical = "camera_color_optical_frame";
constexpr int64_t kT0 = 1'000'000'000'000;
constexpr int64_t kDt = 100'000'000;  // 10 Hz
constexpr double kPi = 3.14159265358979323846;
constexpr double kYawRad = 3.0 * kPi / 180.0;   // the robot's heading relative to the row
constexpr double kOffsetM = 0.05;               // the robot's offset left of the inter-row centre line
constexpr double kStepM = 0.1;                  // driven per frame, along the row

/// T_base_optical: the camera 0.2 m ahead, 0.4 m up, looking along base x (optical z forward, x right, y down).
Eigen::Isometry3d T_base_optical() {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(0.2, 0.0, 0.4);
  return T;
}

/// Two rows at y = +-0.3 m (world), plants 0.4 m apart from x = 0.6 m: plant p (0-based) is left if p is even.
Eigen::Vector3d plant(int p) { return Eigen::Vector3d(0.6 + 0.4 * (p / 2), p % 2 == 0 ? 0.3 : -0.3, 0.3); }
constexpr int kPlants = 12;

/// The robot at frame k: at x = k * step along the row, kOffsetM left of the centre, heading kYawRad off the row.
Eigen::Isometry3d T_world_base(int k) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(kYawRad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(kStepM * k, kOffsetM, 0.0);
  return T;
}

std_msgs::msg::Header header(int64_t t, const std::string& frame) {
  std_msgs::msg::Header h;
  h.stamp(cc::from_nanoseconds(t));
  h.frame_id(frame);
  return h;
}

class Source : public cornfusion::runtime::Component {
 public:
  explicit Source(const ComponentContext& ctx) : Component(ctx) {
    stalks = publisher<corn_msgs::msg::StalkArray>("/stalks/clusters", Qos::reliable());
    motion = publisher<corn_msgs::msg::MotionEstimate>("/fusion/motion", Qos::reliable());
    tf = publisher<tf2_msgs::msg::TFMessage>("/tf_static", Qos::latched());
  }
  void publish_tf() {
    geometry_msgs::msg::TransformStamped m;
    m.header(header(kT0, "base_link"));
    m.child_frame_id(kOptical);
    const Eigen::Isometry3d T = T_base_optical();
    const Eigen::Quaterniond q(T.linear());
    m.transform().rotation().w(q.w());
    m.transform().rotation().x(q.x());
    m.transform().rotation().y(q.y());
    m.transform().rotation().z(q.z());
    m.transform().translation().x(T.translation().x());
    m.transform().translation().y(T.translation().y());
    m.transform().translation().z(T.translation().z());
    tf2_msgs::msg::TFMessage msg;
    msg.transforms().push_back(m);
    tf.publish(std::move(msg));
  }
  /// Frame k: every plant 0.3 .. 2.0 m ahead of base_link except those in `hidden`; stalk id = 256 (p + 1).
  void publish_stalks(int k, const std::set<int>& hidden = {}) {
    corn_msgs::msg::StalkArray a;
    a.header(header(kT0 + k * kDt, kOptical));
    a.method("fill_dbscan");
    const Eigen::Isometry3d T_optical_world = (T_world_base(k) * T_base_optical()).inverse();
    const Eigen::Isometry3d T_base_world = T_world_base(k).inverse();
    for (int p = 0; p < kPlants; ++p) {
      const double x = (T_base_world * plant(p)).x();
      if (x < 0.3 || x > 2.0 || hidden.count(p) != 0) continue;
      corn_msgs::msg::Stalk s;
      s.id(256u * static_cast<uint32_t>(p + 1));
      s.fragment_ids({s.id(), s.id() + 1});
      const Eigen::Vector3d c = T_optical_world * plant(p);
      s.centre().x(c.x());
      s.centre().y(c.y());
      s.centre().z(c.z());
      s.diameter_m(0.02 + 0.001 * (k % 3));  // the running mean of 0.020, 0.021, 0.022, ...
      s.num_points(500);
      a.instance_ids_in().insert(a.instance_ids_in().end(), s.fragment_ids().begin(), s.fragment_ids().end());
      a.stalks().push_back(std::move(s));
    }
    stalks.publish(std::move(a));
  }
  /// The motion of frame k (k >= 1): T_prev_curr = T_world_base(k-1)^-1 T_world_base(k).
  /// yaw_bias_rad: an error added to the increment's yaw (a gyro bias).
  void publish_motion(int k, uint8_t status = corn_msgs::msg::MotionEstimate_Constants::BASE_OK,
                      double yaw_bias_rad = 0.0) {
    corn_msgs::msg::MotionEstimate m;
    m.header(header(kT0 + k * kDt, "base_link"));
    m.previous_stamp(cc::from_nanoseconds(kT0 + (k - 1) * kDt));
    const Eigen::Isometry3d inc = T_world_base(k - 1).inverse() * T_world_base(k) *
                                  Eigen::AngleAxisd(yaw_bias_rad, Eigen::Vector3d::UnitZ());
    const Eigen::Quaterniond q(inc.linear());
    m.base_link_motion().rotation().w(q.w());
    m.base_link_motion().rotation().x(q.x());
    m.base_link_motion().rotation().y(q.y());
    m.base_link_motion().rotation().z(q.z());
    m.base_link_motion().translation().x(inc.translation().x());
    m.base_link_motion().translation().y(inc.translation().y());
    m.base_link_motion().translation().z(inc.translation().z());
    m.base_link_motion_status(status);
    motion.publish(std::move(m));
  }
  Publisher<corn_msgs::msg::StalkArray> stalks;
  Publisher<corn_msgs::msg::MotionEstimate> motion;
  Publisher<tf2_msgs::msg::TFMessage> tf;
};

struct Recorded {
  std::mutex mutex;
  std::vector<std::shared_ptr<const corn_msgs::msg::StalkTracks>> tracks;
  std::vector<std::shared_ptr<const corn_msgs::msg::RowLines>> rows;
  std::size_t size() {
    std::lock_guard<std::mutex> lock(mutex);
    return tracks.size();
  }
};

class Sink : public cornfusion::runtime::Component {
 public:
  Sink(const ComponentContext& ctx, std::shared_ptr<Recorded> rec) : Component(ctx), rec_(std::move(rec)) {
    Qos q = Qos::reliable();
    q.depth = 1000;
    subscribe<corn_msgs::msg::StalkTracks>("/stalks/tracks", q, [this](std::shared_ptr<const corn_msgs::msg::StalkTracks> m) {
      std::lock_guard<std::mutex> lock(rec_->mutex);
      rec_->tracks.push_back(std::move(m));
    });
    subscribe<corn_msgs::msg::RowLines>("/stalks/rows", q, [this](std::shared_ptr<const corn_msgs::msg::RowLines> m) {
      std::lock_guard<std::mutex> lock(rec_->mutex);
      rec_->rows.push_back(std::move(m));
    });
  }

 private:
  std::shared_ptr<Recorded> rec_;
};

class StalkTrackingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void start(ParamValues params, bool with_tf = true) {
    ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr)
        << "libcornfusion_stalks_component.so not found in " << CORNFUSION_BINARY_DIR << "/lib/components";
    ContainerOptions o;
    o.dds.enabled = false;
    o.diagnostics_period_s = 0.0;
    c_ = std::make_unique<Container>(o);
    rec_ = std::make_shared<Recorded>();
    c_->add_factory([this](const ComponentContext& ctx) { return std::make_unique<Sink>(ctx, rec_); },
                    ComponentOptions{"sink", "/", {}, {}, {}, {}, false});
    ComponentOptions so;
    so.name = "stalk_tracking";
    so.parameters = std::move(params);
    stage_ = &c_->add(kClass, so);
    src_ = static_cast<Source*>(&c_->add_factory([](const ComponentContext& ctx) { return std::make_unique<Source>(ctx); },
                                                 ComponentOptions{"source", "/", {}, {}, {}, {}, false}));
    c_->start();
    if (with_tf) publish_tf();
  }
  void publish_tf() {
    const uint64_t before = count("tf_static_transforms");
    src_->publish_tf();
    ASSERT_TRUE(Container::wait_for([&] { return count("tf_static_transforms") > before; }, std::chrono::seconds(5)));
  }
  void TearDown() override {
    if (c_) c_->shutdown(true);
  }
  uint64_t count(const std::string& name) {
    const auto c = stage_->counters();
    return c.count(name) ? c.at(name) : 0;
  }
  bool wait_for_frames(std::size_t n) {
    return Container::wait_for([&] { return rec_->size() >= n; }, std::chrono::seconds(10));
  }
  /// Per plant (stalk id / 256 - 1), the track ids it was seen with over the recorded frames.
  std::map<int, std::set<uint32_t>> ids_of_plants() {
    std::lock_guard<std::mutex> lock(rec_->mutex);
    std::map<int, std::set<uint32_t>> ids;
    for (const auto& f : rec_->tracks) {
      for (const auto& t : f->tracks()) {
        if (t.frames_since_seen() == 0) ids[static_cast<int>(t.stalk_id() / 256) - 1].insert(t.track_id());
      }
    }
    return ids;
  }

  std::unique_ptr<Container> c_;
  std::shared_ptr<Recorded> rec_;
  cornfusion::runtime::Component* stage_ = nullptr;
  Source* src_ = nullptr;
};

constexpr int kFrames = 12;

// 12 frames, 1.2 m of driving: about 8 plants in view at a time, every plant seen from several positions. Plant 4
// is hidden (a leaf in front of it) in frames 3-6 and seen again from frame 7 on: it keeps its id.
TEST_F(StalkTrackingTest, EachPlantKeepsOneIdWithTheMotionEstimate) {
  start({{"max_pending_frames", int64_t{100}}});  // every frame waits for its MotionEstimate, however late
  for (int k = 0; k < kFrames; ++k) {
    if (k >= 1) src_->publish_motion(k);
    src_->publish_stalks(k, k >= 3 && k <= 6 ? std::set<int>{4} : std::set<int>{});
  }
  ASSERT_TRUE(wait_for_frames(kFrames));
  const auto ids = ids_of_plants();
  std::set<uint32_t> all;
  for (const auto& [p, s] : ids) {
    EXPECT_EQ(s.size(), 1u) << "plant " << p;
    all.insert(s.begin(), s.end());
  }
  EXPECT_EQ(all.size(), ids.size());  // no two plants share an id
  EXPECT_GE(ids.size(), 10u);
  EXPECT_EQ(count("frames_out"), static_cast<uint64_t>(kFrames));
  EXPECT_EQ(count("tracks_new"), ids.size());
  EXPECT_EQ(count("odometry_missing"), 0u);

  std::lock_guard<std::mutex> lock(rec_->mutex);
  const auto& last = *rec_->tracks.back();
  EXPECT_EQ(last.header().frame_id(), "base_link");
  EXPECT_EQ(last.odom_frame(), "odom");
  EXPECT_EQ(last.odometry_status(), tc::ODOMETRY_OK);
  // odom = base_link at frame 0: the last pose is T_world_base(0)^-1 T_world_base(11), exact to rounding.
  const Eigen::Isometry3d T = T_world_base(0).inverse() * T_world_base(kFrames - 1);
  EXPECT_NEAR(last.base_pose().position().x(), T.translation().x(), 1e-9);
  EXPECT_NEAR(last.base_pose().position().y(), T.translation().y(), 1e-9);
  // Positions: every track at its plant, in base_link of the last frame and in odom (noise-free centres).
  const Eigen::Isometry3d T_base_world = T_world_base(kFrames - 1).inverse();
  for (const auto& t : last.tracks()) {
    if (t.frames_since_seen() != 0) continue;
    const Eigen::Vector3d p = T_base_world * plant(static_cast<int>(t.stalk_id() / 256) - 1);
    EXPECT_NEAR(t.position().x(), p.x(), 1e-9);
    EXPECT_NEAR(t.position().y(), p.y(), 1e-9);
    EXPECT_EQ(t.fragment_ids().size(), 2u);
    EXPECT_GE(t.observations(), 1u);
  }
  // Plant 4: hidden 4 frames, then seen 5 more: 3 + 5 observations, one id; in frame 5 it was listed unseen.
  const auto& hidden_frame = *rec_->tracks[5];
  bool listed_unseen = false;
  for (const auto& t : hidden_frame.tracks()) listed_unseen = listed_unseen || (t.frames_since_seen() == 3 && t.stalk_id() == 0);
  EXPECT_TRUE(listed_unseen);
}

// The odometry's yaw drifts 0.7 deg a frame (7.7 deg by the last frame: a stalk 2 m ahead 27 cm off). The tracker
// corrects it against the confirmed stalks: every plant keeps one id and the positions in base_link are the plants'
// to 1 cm. The published base_pose (odom = base_link at frame 0) is left with at most the drift of the frames before
// the first tracks were confirmed (min_observations 3: 3 x 0.7 deg; the tracks took those drifted centres in), not
// the 7.7 deg of the odometry.
TEST_F(StalkTrackingTest, AYawDriftOfTheOdometryIsCorrectedAgainstTheStalks) {
  start({{"max_pending_frames", int64_t{100}}});
  const double bias = 0.7 * kPi / 180.0;
  for (int k = 0; k < kFrames; ++k) {
    if (k >= 1) src_->publish_motion(k, corn_msgs::msg::MotionEstimate_Constants::BASE_OK, bias);
    src_->publish_stalks(k);
  }
  ASSERT_TRUE(wait_for_frames(kFrames));
  const auto ids = ids_of_plants();
  std::set<uint32_t> all;
  for (const auto& [p, s] : ids) {
    EXPECT_EQ(s.size(), 1u) << "plant " << p;
    all.insert(s.begin(), s.end());
  }
  EXPECT_EQ(all.size(), ids.size());
  EXPECT_GT(count("drift_corrections"), 0u);
  std::lock_guard<std::mutex> lock(rec_->mutex);
  const auto& last = *rec_->tracks.back();
  const Eigen::Isometry3d T = T_world_base(0).inverse() * T_world_base(kFrames - 1);
  const auto& q = last.base_pose().orientation();
  const double yaw = std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()), 1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
  const Eigen::Vector3d x_axis = T.linear().col(0);
  EXPECT_NEAR(yaw, std::atan2(x_axis.y(), x_axis.x()), 3.0 * bias);
  // That yaw error over the 1.1 m driven, plus the 0.3 m lever of the stalks' centroid beyond: 1.4 m x 2.1 deg.
  EXPECT_NEAR(last.base_pose().position().y(), T.translation().y(), 1.4 * 3.0 * bias);
  EXPECT_NEAR(last.base_pose().position().x(), T.translation().x(), 0.01);
  const Eigen::Isometry3d T_base_world = T_world_base(kFrames - 1).inverse();
  for (const auto& t : last.tracks()) {
    if (t.frames_since_seen() != 0) continue;
    const Eigen::Vector3d p = T_base_world * plant(static_cast<int>(t.stalk_id() / 256) - 1);
    EXPECT_NEAR(t.position().x(), p.x(), 0.01);
    EXPECT_NEAR(t.position().y(), p.y(), 0.01);
  }
}

// The control: the same drive without odometry. The stalks move 10 cm towards the robot per frame, beyond the 8 cm
// gate, so the tracker starts new tracks; with the odometry it does not (previous test).
TEST_F(StalkTrackingTest, WithoutOdometryTheMovingRobotLosesTheIds) {
  start({{"odometry", std::string("none")}});
  for (int k = 0; k < 4; ++k) src_->publish_stalks(k);
  ASSERT_TRUE(wait_for_frames(4));
  std::size_t switched = 0;
  for (const auto& [p, s] : ids_of_plants()) switched += s.size() > 1 ? 1 : 0;
  EXPECT_GE(switched, 4u);
  std::lock_guard<std::mutex> lock(rec_->mutex);
  EXPECT_EQ(rec_->tracks.back()->odometry_status(), tc::ODOMETRY_NONE);
}

// Row lines from the confirmed tracks (three observations): the rows at y = +-0.3 m seen from a robot 5 cm left of
// the centre line and turned 3 deg left of the row: lateral offset +5 cm, the row at -3 deg from the robot's x axis
// (heading error +3 deg). Noise-free positions: exact to rounding.
TEST_F(StalkTrackingTest, RowLinesGiveTheRobotsOffsetAndHeading) {
  start({{"max_pending_frames", int64_t{100}}});
  for (int k = 0; k < 6; ++k) {
    if (k >= 1) src_->publish_motion(k);
    src_->publish_stalks(k);
  }
  ASSERT_TRUE(wait_for_frames(6));
  ASSERT_TRUE(Container::wait_for(
      [&] {
        std::lock_guard<std::mutex> lock(rec_->mutex);
        return rec_->rows.size() >= 6;
      },
      std::chrono::seconds(10)));
  std::lock_guard<std::mutex> lock(rec_->mutex);
  EXPECT_FALSE(rec_->rows[0]->valid());  // nothing confirmed yet
  EXPECT_TRUE(std::isnan(rec_->rows[0]->lateral_offset_m()));
  const auto& r = *rec_->rows.back();
  ASSERT_TRUE(r.valid());
  EXPECT_EQ(r.header().frame_id(), "base_link");
  EXPECT_TRUE(r.left().valid());
  EXPECT_TRUE(r.right().valid());
  EXPECT_NEAR(r.lateral_offset_m(), kOffsetM, 1e-9);
  EXPECT_NEAR(r.heading_rad(), -kYawRad, 1e-9);
  EXPECT_NEAR(r.heading_error_rad(), kYawRad, 1e-9);
  // Left line 0.25 m left of the robot, right line 0.35 m right, measured perpendicular to the row.
  EXPECT_NEAR(r.left().offset_m(), 0.3 - kOffsetM, 1e-9);
  EXPECT_NEAR(r.right().offset_m(), -0.3 - kOffsetM, 1e-9);
  EXPECT_NEAR(r.left().rms_m(), 0.0, 1e-9);
  EXPECT_GT(r.quality(), 0.99);
  EXPECT_EQ(r.num_stalks(), r.left().num_stalks() + r.right().num_stalks());
}

// MotionEstimate says BASE_MISSING for frame 2 (identity increment): the frame is tracked with it and flagged;
// frames whose MotionEstimate never comes are tracked with the newest pose once max_pending_frames newer frames
// wait. No crash, every frame goes out.
TEST_F(StalkTrackingTest, MissingOdometryIsCountedAndFlagged) {
  start({{"max_pending_frames", int64_t{2}}});
  src_->publish_stalks(0);
  src_->publish_stalks(1);  // two frames wait: not more than max_pending_frames
  src_->publish_motion(1);  // gives frames 0 (the chain's start) and 1 their poses
  ASSERT_TRUE(wait_for_frames(2));
  src_->publish_stalks(2);
  src_->publish_motion(2, corn_msgs::msg::MotionEstimate_Constants::BASE_MISSING);
  ASSERT_TRUE(wait_for_frames(3));
  EXPECT_EQ(count("odometry_missing"), 1u);
  {
    std::lock_guard<std::mutex> lock(rec_->mutex);
    EXPECT_EQ(rec_->tracks[2]->odometry_status(), tc::ODOMETRY_MISSING);
  }
  for (int k = 3; k < 7; ++k) src_->publish_stalks(k);  // no motion at all from here on
  ASSERT_TRUE(wait_for_frames(5));
  EXPECT_GE(count("odometry_missing"), 3u);
  std::lock_guard<std::mutex> lock(rec_->mutex);
  EXPECT_EQ(rec_->tracks[3]->odometry_status(), tc::ODOMETRY_MISSING);
}

// No /tf_static: counted, an empty StalkTracks goes out; once it arrives the stalks are tracked.
TEST_F(StalkTrackingTest, MissingExtrinsicsAreCounted) {
  start({{"odometry", std::string("none")}}, false);
  src_->publish_stalks(0);
  ASSERT_TRUE(wait_for_frames(1));
  EXPECT_EQ(count("extrinsics_missing"), 1u);
  {
    std::lock_guard<std::mutex> lock(rec_->mutex);
    EXPECT_TRUE(rec_->tracks[0]->tracks().empty());
  }
  publish_tf();
  src_->publish_stalks(1);
  ASSERT_TRUE(wait_for_frames(2));
  std::lock_guard<std::mutex> lock(rec_->mutex);
  EXPECT_FALSE(rec_->tracks[1]->tracks().empty());
}

TEST_F(StalkTrackingTest, RejectsBadParameters) {
  ASSERT_NE(cornfusion::runtime::ComponentRegistry::instance().find(kClass), nullptr);
  ContainerOptions o;
  o.dds.enabled = false;
  Container c(o);
  for (const auto& [name, value] : ParamValues{{"odometry", std::string("wheels")},
                                               {"gate_m", 0.0},
                                               {"gate_m", std::nan("")},
                                               {"row_spacing_m", -1.0},
                                               {"max_pending_frames", int64_t{0}},
                                               {"row_max_x_m", -2.0}}) {
    ComponentOptions so;
    so.name = "stalk_tracking";
    so.parameters = {{name, value}};
    EXPECT_THROW(c.add(kClass, so), std::exception) << name;
  }
}

}  // namespace
