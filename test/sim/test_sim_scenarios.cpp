// The scenarios as shipped (launch_yaml/scenarios/*.yaml + config/scenarios/*.yaml + config/rig.yaml), read by
// the launch loader exactly as `corn launch` reads them, then run through the Simulation library: each
// reproduces its paper experiment's protocol (sites, poses, steps), leaf occlusion fragments the turntable's
// stalk, the gripper moves only its leaf, dense leaves overlap; bad scenario values are file:line errors.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "cornfusion/runtime/launch.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/parameters.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "cornfusion/sim/mesh.hpp"
#include "cornfusion/sim/scene.hpp"
#include "cornfusion/sim/simulation.hpp"

namespace {

using cornfusion::runtime::ComponentRegistry;
using cornfusion::runtime::LaunchError;
using cornfusion::runtime::ParamBinder;
namespace sim = cornfusion::sim;

constexpr const char* kClass = "cornfusion::sim::FieldSimulator";
const std::string kRoot = CORNFUSION_SOURCE_DIR;

class ScenarioTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cornfusion::runtime::load_component_libraries({std::string(CORNFUSION_BINARY_DIR) + "/lib/components"});
  }
  void SetUp() override { ASSERT_NE(ComponentRegistry::instance().find(kClass), nullptr); }

  /// The simulator's parameters as launch_yaml/scenarios/<name>.yaml gives them.
  static sim::SimulationParams load(const std::string& name, const std::vector<std::string>& overrides = {}) {
    const auto launch = cornfusion::runtime::load_launch_file(kRoot + "/launch_yaml/scenarios/" + name + ".yaml",
                                                              overrides, ComponentRegistry::instance());
    for (const auto& p : launch.processes) {
      for (const auto& c : p.components) {
        if (c.class_name == kClass) return ParamBinder<sim::SimulationParams>().build(c.options.parameters);
      }
    }
    ADD_FAILURE() << name << ": no simulator";
    return {};
  }

  /// A smaller camera for speed (the same FOV, so the same view).
  static void small_camera(sim::SimulationParams& p, int width = 320, int height = 240) {
    p.camera_width = width;
    p.camera_height = height;
  }
};

/// The camera frame index nearest sim time t.
int64_t frame_at(const sim::SimulationParams& p, double t_s) { return std::llround(t_s * p.camera_rate_hz); }

/// Pixels per instance id.
std::map<int32_t, int> pixel_counts(const cv::Mat& ids) {
  std::map<int32_t, int> n;
  for (int r = 0; r < ids.rows; ++r) {
    for (int c = 0; c < ids.cols; ++c) ++n[ids.at<int32_t>(r, c)];
  }
  return n;
}

TEST_F(ScenarioTest, EveryScenarioLoadsAndBuilds) {
  for (const char* name : {"drive", "field_row", "lab_ranging_points", "lab_leaf_curl", "turntable", "dense_leaves"}) {
    SCOPED_TRACE(name);
    sim::SimulationParams p = load(name);
    EXPECT_EQ(p.scenario, name);
    EXPECT_EQ(p.camera_width, 640);  // config/rig.yaml
    EXPECT_DOUBLE_EQ(p.camera_hfov_deg, 69.4);
    small_camera(p, 64, 48);
    sim::Simulation s(p);
    EXPECT_GE(s.field().plants.size(), 1u);
    const sim::CameraShot shot = s.camera_frame(0);
    EXPECT_EQ(shot.frame.rgb8.cols, 64);
  }
}

TEST_F(ScenarioTest, CameraStandInsAreOnByDefaultAndCanBeSwitchedOff) {
  sim::SimulationParams p = load("field_row");
  small_camera(p, 64, 48);
  EXPECT_TRUE(p.camera_stand_ins);
  const sim::Simulation with(p);
  EXPECT_GT(with.scene().stand_in_count(), with.field().plants.size());  // leaves, stalks, soil tiles
  p.camera_stand_ins = false;
  const sim::Simulation without(p);
  EXPECT_EQ(without.scene().stand_in_count(), 0u);
}

TEST_F(ScenarioTest, FieldRowSitesSeeEightPlantsAheadTwoMorePerSite) {
  sim::SimulationParams p = load("field_row");
  small_camera(p);
  sim::Simulation s(p);
  ASSERT_EQ(s.trajectory().params().stop_x_m.size(), 10u);
  const auto& plants = s.field().plants;
  for (uint32_t site = 1; site <= 10; ++site) {
    SCOPED_TRACE("site " + std::to_string(site));
    const double arrive = s.trajectory().stop_arrival_s(site - 1);
    const double t = arrive + 0.5 * p.site_dwell_s;
    EXPECT_EQ(s.state_at(t).site, site);
    EXPECT_NEAR(s.trajectory().T_world_base(t).translation().x(), p.first_site_x_m + (site - 1) * p.site_spacing_m, 1e-9);
    EXPECT_EQ(s.state_at(arrive - 0.5).site, 0u);  // moving: no site
    // The 8 plants nearest ahead of the camera beyond 30 cm are 2k-1 .. 2k+6 ...
    const sim::CameraShot shot = s.camera_frame(frame_at(p, t));
    const Eigen::Isometry3d T_base_world = shot.T_world_base.inverse();
    std::vector<std::pair<double, uint32_t>> ahead;
    for (const sim::Plant& plant : plants) {
      const double x_cam = (T_base_world * plant.base_world).x() - p.camera_xyz_m[0];
      if (x_cam > 0.3) ahead.emplace_back(x_cam, plant.plant_id);
    }
    std::sort(ahead.begin(), ahead.end());
    ASSERT_GE(ahead.size(), 8u);
    std::set<uint32_t> nearest;
    for (std::size_t i = 0; i < 8; ++i) nearest.insert(ahead[i].second);
    std::set<uint32_t> expected;
    for (uint32_t id = 2 * site - 1; id <= 2 * site + 6; ++id) expected.insert(id);
    EXPECT_EQ(nearest, expected);
    // ... and the camera sees every one of them (its stalk or leaves).
    const auto counts = pixel_counts(shot.frame.instance_id);
    for (uint32_t id : expected) {
      const sim::Plant* plant = s.field().find_plant(id);
      ASSERT_NE(plant, nullptr);
      int px = 0;
      if (auto it = counts.find(static_cast<int32_t>(plant->stalk.instance_id)); it != counts.end()) px += it->second;
      for (const sim::Leaf& leaf : plant->leaves) {
        if (auto it = counts.find(static_cast<int32_t>(leaf.instance_id)); it != counts.end()) px += it->second;
      }
      EXPECT_GT(px, 20) << "plant " << id;
    }
  }
  EXPECT_EQ(s.end_ns(), static_cast<int64_t>(std::llround((s.trajectory().stop_arrival_s(9) + p.site_dwell_s) * 1e9)));
}

TEST_F(ScenarioTest, LabRangingPointsStopsAtFourPointsBesideThePlant) {
  const sim::SimulationParams p = load("lab_ranging_points");
  sim::Simulation s(p);
  ASSERT_EQ(s.field().plants.size(), 1u);
  const sim::Plant& plant = s.field().plants.front();
  EXPECT_NEAR(plant.base_world.y(), 0.30, 1e-12);  // 30 cm beside the robot's line
  const auto& stops = s.trajectory().params().stop_x_m;
  ASSERT_EQ(stops.size(), 4u);
  const std::vector<uint32_t> ids = {4, 3, 2, 1};  // visited far to near; point 1 is nearest, as in Table 2
  for (std::size_t i = 0; i < 4; ++i) {
    if (i > 0) {
      EXPECT_NEAR(stops[i] - stops[i - 1], 0.40, 1e-12);  // 40 cm apart
    }
    const double t = s.trajectory().stop_arrival_s(i) + 1.0;
    EXPECT_EQ(s.state_at(t).site, ids[i]);
    const sim::BaseState st = s.trajectory().state(t);
    EXPECT_LT(st.v_world_mps.norm(), 1e-9);  // standing
    EXPECT_NEAR(st.T_world_base.translation().y(), 0.0, 1e-3);
    EXPECT_LT(st.T_world_base.translation().x(), plant.base_world.x());  // looking forward past the plant
  }
}

TEST_F(ScenarioTest, LabRangingPointsTruthMovesWithTheSites) {
  // The per-object truth at the four points. Points 4, 3, 2 see the stalk: its mean forward distance falls by
  // the 40 cm the robot moved between points (the stalk is nearly vertical: tilt <= 2 deg over the visible
  // ~0.3 m), and lies between the near and the far side of the stalk's surface. At point 1 (nearest) the
  // stalk is beside the camera, outside its 69 deg view (the paper's point 1 has leaf points behind the
  // sensor plane: only leaves reaching across the robot's line are seen there).
  sim::SimulationParams p = load("lab_ranging_points");
  sim::Simulation s(p);
  const sim::Plant& plant = s.field().plants.front();
  std::vector<double> stalk_distance;
  for (std::size_t i = 0; i < 4; ++i) {
    const double t = s.trajectory().stop_arrival_s(i) + 1.0;
    const sim::CameraShot shot = s.camera_frame(frame_at(p, t));
    const std::vector<sim::ObjectTruth> truth = s.object_truth(shot);
    const sim::ObjectTruth* stalk = nullptr;
    for (const sim::ObjectTruth& o : truth) {
      EXPECT_EQ(o.plant_id, 1u);
      EXPECT_NE(o.object_class, sim::kClassSoil);
      EXPECT_GE(o.visible_pixels, 3u);
      EXPECT_GE(o.range.num_points_used, 1u);
      // The extremes are points of the object: between its nearest and farthest visible point.
      for (const auto* e : {&o.range.left, &o.range.right, &o.range.top, &o.range.bottom}) {
        EXPECT_TRUE(std::isfinite(e->depth_m));
        EXPECT_NEAR(e->depth_m, e->point_base_link_m.x(), 1e-12);
      }
      if (o.instance_id == plant.stalk.instance_id) stalk = &o;
    }
    if (i == 3) {
      EXPECT_EQ(stalk, nullptr) << "point 1: the stalk is outside the camera's view";
      break;
    }
    ASSERT_NE(stalk, nullptr) << "point " << i;
    const double base_x = (shot.T_world_base.inverse() * plant.base_world).x();
    const double r = 0.5 * p.stalk_base_diameter_m[1];
    EXPECT_GT(stalk->range.mean_forward_distance_m, base_x - r - 0.01);
    EXPECT_LT(stalk->range.mean_forward_distance_m, base_x + 0.02);
    stalk_distance.push_back(stalk->range.mean_forward_distance_m);
  }
  ASSERT_EQ(stalk_distance.size(), 3u);
  for (std::size_t i = 1; i < 3; ++i) EXPECT_NEAR(stalk_distance[i - 1] - stalk_distance[i], 0.40, 0.02);
}

TEST_F(ScenarioTest, LeafCurlGripperMovesOnlyItsLeafThroughTheThirteenPoses) {
  sim::SimulationParams p = load("lab_leaf_curl");
  small_camera(p);
  sim::Simulation s(p);
  ASSERT_EQ(p.curl_rotation_deg.size(), 13u);
  EXPECT_DOUBLE_EQ(p.curl_rotation_deg.front(), -90.0);
  EXPECT_DOUBLE_EQ(p.curl_translation_m.back(), 0.09);
  EXPECT_EQ(s.end_ns(), static_cast<int64_t>(std::llround(3 * 13 * p.pose_dwell_s * 1e9)));
  const sim::Plant& plant = s.field().plants.front();
  for (uint32_t group = 1; group <= 3; ++group) {
    SCOPED_TRACE("group " + std::to_string(group));
    const auto gripped = static_cast<int32_t>(plant.leaves.at(static_cast<std::size_t>(p.curl_leaf_nodes[group - 1])).instance_id);
    auto pose_frame = [&](int pose) {
      const double t = ((group - 1) * 13 + (pose - 1) + 0.5) * p.pose_dwell_s;
      const sim::ScenarioState st = s.state_at(t);
      EXPECT_EQ(st.group, group);
      EXPECT_EQ(st.step, static_cast<uint32_t>(pose));
      EXPECT_EQ(s.subject_instance_id(st), static_cast<uint32_t>(gripped));  // GroundTruth.subject_instance_id
      return s.camera_frame(frame_at(p, t)).frame.instance_id.clone();
    };
    const cv::Mat neutral = pose_frame(7);  // 0 deg, 0 cm
    for (int pose : {1, 13}) {
      const cv::Mat moved = pose_frame(pose);
      int changed = 0;
      int foreign = 0;
      for (int r = 0; r < moved.rows; ++r) {
        for (int c = 0; c < moved.cols; ++c) {
          const int32_t a = neutral.at<int32_t>(r, c);
          const int32_t b = moved.at<int32_t>(r, c);
          if (a == b) continue;
          ++changed;
          foreign += a != gripped && b != gripped;  // a change not involving the gripped leaf
        }
      }
      EXPECT_GT(changed, 50) << "pose " << pose << ": the leaf did not move in the image; gripped " << gripped
                             << " px " << cv::countNonZero(moved == gripped) << " vs " << cv::countNonZero(neutral == gripped);
      EXPECT_EQ(foreign, 0) << "pose " << pose;
    }
  }
}

/// Stalk segments in a frame: 8-connected components of the stalk's pixels larger than `min_px`.
int stalk_segments(const cv::Mat& ids, int32_t stalk_id, int min_px) {
  cv::Mat mask = (ids == stalk_id);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8);
  int segments = 0;
  for (int i = 1; i < n; ++i) segments += stats.at<int>(i, cv::CC_STAT_AREA) >= min_px;
  return segments;
}

TEST_F(ScenarioTest, TurntableLeafOcclusionFragmentsTheVisibleStalk) {
  sim::SimulationParams p = load("turntable");
  small_camera(p);
  sim::Simulation s(p);
  ASSERT_EQ(p.turntable_steps, 72);
  EXPECT_EQ(s.end_ns(), static_cast<int64_t>(std::llround(72 * p.pose_dwell_s * 1e9)));
  const sim::Plant& plant = s.field().plants.front();
  const auto stalk = static_cast<int32_t>(plant.stalk.instance_id);
  std::map<int, int> histogram;  // segments -> steps
  cv::Mat previous;
  int unchanged = 0;
  for (int step = 1; step <= 72; ++step) {
    const double t = (step - 0.5) * p.pose_dwell_s;
    ASSERT_EQ(s.state_at(t).step, static_cast<uint32_t>(step));
    const cv::Mat ids = s.camera_frame(frame_at(p, t)).frame.instance_id;
    ++histogram[stalk_segments(ids, stalk, 15)];
    if (!previous.empty()) unchanged += cv::countNonZero(ids != previous) == 0;
    previous = ids.clone();
  }
  std::string text;
  for (const auto& [segments, steps] : histogram) text += std::to_string(segments) + " segments: " + std::to_string(steps) + " steps; ";
  SCOPED_TRACE(text);
  int fragmented = 0;
  for (const auto& [segments, steps] : histogram) fragmented += segments >= 2 ? steps : 0;
  EXPECT_EQ(fragmented, 72) << "every step must show the stalk in >= 2 separate pieces";
  EXPECT_GE(histogram[3], 36) << "the paper's model: three visible segments at most steps";
  EXPECT_EQ(unchanged, 0) << "the plant must turn between steps";
}

TEST_F(ScenarioTest, DenseLeavesOfNeighbouringPlantsOverlap) {
  // Overlap in space (looking along a row every field's leaves overlap in the image): the share of
  // neighbouring plant pairs of a row whose leaf blades come within 2 cm of each other somewhere.
  auto touching_share = [](const std::string& name) {
    const sim::SimulationParams p = load(name);
    const sim::Field field = sim::generate_field([&] {
      sim::Simulation s(p);  // the field exactly as the scenario builds it
      return s.field().params;
    }());
    std::map<std::pair<int, int>, std::vector<Eigen::Vector3f>> blade;  // (row, index in row) -> leaf vertices
    for (const sim::Plant& plant : field.plants) {
      auto& v = blade[{plant.row_index, plant.index_in_row}];
      for (const sim::Leaf& leaf : plant.leaves) {
        const sim::TriangleMesh m = sim::mesh_leaf(leaf, plant.plant_id);
        v.insert(v.end(), m.vertices_world.begin(), m.vertices_world.end());
      }
    }
    int pairs = 0;
    int touching = 0;
    for (const auto& [key, a] : blade) {
      const auto next = blade.find({key.first, key.second + 1});
      if (next == blade.end()) continue;
      ++pairs;
      bool close = false;
      for (std::size_t i = 0; i < a.size() && !close; ++i) {
        for (const Eigen::Vector3f& q : next->second) {
          if ((a[i] - q).squaredNorm() < 0.02f * 0.02f) {
            close = true;
            break;
          }
        }
      }
      touching += close;
    }
    return pairs > 0 ? static_cast<double>(touching) / pairs : 0.0;
  };
  const double dense = touching_share("dense_leaves");
  const double sparse = touching_share("field_row");
  std::cout << "neighbouring plants with touching leaves: dense_leaves " << dense << ", field_row " << sparse << "\n";
  EXPECT_GT(dense, 0.5) << "dense " << dense;
  EXPECT_GT(dense, 2.0 * sparse) << "dense " << dense << " vs field_row " << sparse;
}

TEST_F(ScenarioTest, CameraFramesAreRandomAccessAndReproducible) {
  sim::SimulationParams p = load("lab_ranging_points");
  small_camera(p, 96, 72);
  sim::Simulation a(p);
  sim::Simulation b(p);
  const cv::Mat a0 = a.camera_frame(0).frame.depth_mm.clone();
  const cv::Mat a5 = a.camera_frame(5).frame.depth_mm.clone();
  const cv::Mat b5 = b.camera_frame(5).frame.depth_mm.clone();  // without frames 0..4 first
  const cv::Mat b0 = b.camera_frame(0).frame.depth_mm.clone();
  EXPECT_EQ(cv::countNonZero(a5 != b5), 0);
  EXPECT_EQ(cv::countNonZero(a0 != b0), 0);
  EXPECT_GT(cv::countNonZero(a0 != a5), 0);  // another frame, other noise
}

TEST_F(ScenarioTest, CalibrationErrorChangesOnlyThePublishedCameraExtrinsics) {
  sim::SimulationParams p = load("lab_ranging_points", {});
  p.calib_error_rpy_deg = {0.0, 1.0, 0.0};
  p.calib_error_xyz_m = {0.01, 0.0, 0.0};
  sim::Simulation s(p);
  const Eigen::Isometry3d d = s.extrinsics().T_base_camera_optical.inverse() * s.published_extrinsics().T_base_camera_optical;
  EXPECT_NEAR(Eigen::AngleAxisd(d.rotation()).angle(), 1.0 * M_PI / 180.0, 1e-9);
  EXPECT_NEAR((s.published_extrinsics().T_base_camera_optical.translation() - s.extrinsics().T_base_camera_optical.translation()).x(),
              0.01, 1e-9);
  EXPECT_TRUE(s.published_extrinsics().T_base_lidar.isApprox(s.extrinsics().T_base_lidar));
}

/// One bad scenario file: where the error must point and what it must say.
struct BadScenario {
  std::string name;
  std::string launch;     ///< in test/sim/scenarios/
  std::string error_file; ///< relative to test/sim/scenarios/
  int line;
  int column;
  std::vector<std::string> says;
};
void PrintTo(const BadScenario& c, std::ostream* os) { *os << c.name; }

class BadScenarioTest : public ScenarioTest, public ::testing::WithParamInterface<BadScenario> {};

TEST_P(BadScenarioTest, IsAFileLineErrorBeforeAnythingStarts) {
  const BadScenario& c = GetParam();
  const std::string dir = kRoot + "/test/sim/scenarios/";
  try {
    cornfusion::runtime::load_launch_file(dir + c.launch, {}, ComponentRegistry::instance());
    FAIL() << c.launch << " loaded";
  } catch (const LaunchError& e) {
    EXPECT_EQ(e.file(), dir + c.error_file) << e.what();
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_EQ(e.column(), c.column) << e.what();
    for (const std::string& s : c.says) EXPECT_NE(std::string(e.what()).find(s), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Sim, BadScenarioTest,
    ::testing::Values(
        BadScenario{"NegativeSpacing", "negative_spacing.yaml", "config/scenarios/negative_spacing.yaml", 3, 18,
                    {"parameter 'plant_spacing_m'", "-0.4 is outside (0, 5]"}},
        BadScenario{"FovOf180Degrees", "fov_180.yaml", "config/scenarios/fov_180.yaml", 2, 18,
                    {"parameter 'camera_hfov_deg'", "180 is outside (0, 180)"}},
        BadScenario{"UnknownKey", "unknown_key.yaml", "config/scenarios/unknown_key.yaml", 3, 1,
                    {"unknown parameter 'plant_spacing'", "did you mean 'plant_spacing_m'"}},
        BadScenario{"RangeMinAboveMax", "range_min_above_max.yaml", "config/scenarios/range_min_above_max.yaml", 2, 16,
                    {"parameter 'leaf_length_m'", "min 0.9", "above max 0.4"}},
        BadScenario{"SitesNotAhead", "sites_not_ahead.yaml", "config/scenarios/sites_not_ahead.yaml", 4, 12,
                    {"parameter 'sites_x_m'", "must increase along the drive"}}),
    [](const ::testing::TestParamInfo<BadScenario>& i) { return i.param.name; });

}  // namespace
