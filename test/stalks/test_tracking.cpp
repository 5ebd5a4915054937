// Stalk tracking across frames (cornfusion/stalks/tracking.hpp): stable ids along a drive, gating,
// greedy nearest-neighbour association, running refinement, confirmation, forgetting, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "cornfusion/stalks/error.hpp"
#include "cornfusion/stalks/tracking.hpp"

namespace st = cornfusion::stalks;
using Eigen::Vector3d;

namespace {

st::StalkObservation obs(double x, double y, double z = 0.2, double d = st::kNaN) {
  st::StalkObservation o;
  o.centre_m = Vector3d(x, y, z);
  o.diameter_m = d;
  return o;
}

}  // namespace

TEST(StalkTracker, StableIdsAlongADrive) {
  // Two rows of 12 plants 0.3 m apart (y = +-0.3), the robot drives 2 cm a frame for 60 frames and sees
  // the stalks 0.3-1.5 m ahead; each observed centre jitters by 1 cm (what a frame sees of the stalk
  // changes), diameters by 3 mm; the odometry frame is the field's.
  std::mt19937 rng(41);
  std::normal_distribution<double> jitter(0.0, 0.01), djitter(0.0, 0.003);
  std::vector<Vector3d> truth;
  for (int k = 0; k < 12; ++k) {
    truth.emplace_back(0.5 + 0.3 * k, 0.3, 0.0);
    truth.emplace_back(0.6 + 0.3 * k, -0.3, 0.0);
  }
  st::StalkTracker tracker({});
  std::map<std::size_t, std::set<std::uint64_t>> ids_of_truth;
  std::map<std::size_t, int> seen;
  for (int frame = 0; frame < 60; ++frame) {
    const double robot_x = 0.02 * frame;
    std::vector<st::StalkObservation> observations;
    std::vector<std::size_t> which;
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const double ahead = truth[k].x() - robot_x;
      if (ahead < 0.3 || ahead > 1.5) continue;
      observations.push_back(obs(truth[k].x() + jitter(rng), truth[k].y() + jitter(rng), 0.1 + 0.3 * (frame % 3),
                                 0.025 + djitter(rng)));
      which.push_back(k);
    }
    const st::TrackerUpdate u = tracker.update(observations);
    for (std::size_t i = 0; i < which.size(); ++i) {
      ids_of_truth[which[i]].insert(u.id_of_observation[i]);
      ++seen[which[i]];
    }
  }
  std::set<std::uint64_t> all;
  for (const auto& [k, ids] : ids_of_truth) {
    EXPECT_EQ(ids.size(), 1u) << "plant " << k << " changed id";
    all.insert(*ids.begin());
  }
  EXPECT_EQ(all.size(), ids_of_truth.size()) << "two plants share an id";
  ASSERT_EQ(tracker.tracks().size(), ids_of_truth.size());
  for (const auto& [k, ids] : ids_of_truth) {
    const auto it = std::find_if(tracker.tracks().begin(), tracker.tracks().end(),
                                 [&](const st::TrackedStalk& t) { return t.id == *ids.begin(); });
    ASSERT_NE(it, tracker.tracks().end());
    EXPECT_EQ(it->observations, seen[k]);
    // The mean of n jittered centres: 1 cm / sqrt(n) per axis; 4 sigma.
    const double tol = 4.0 * 0.01 * std::sqrt(2.0 / seen[k]);
    EXPECT_LT((it->position_m.head<2>() - truth[k].head<2>()).norm(), tol) << "plant " << k;
    EXPECT_NEAR(it->diameter_m, 0.025, 4.0 * 0.003 / std::sqrt(seen[k]));
    EXPECT_EQ(it->confirmed, seen[k] >= 3);
  }
}

TEST(StalkTracker, GateSeparatesNewStalks) {
  st::StalkTracker tracker({});  // gate 0.08 m
  tracker.update({obs(1.0, 0.3)});
  const st::TrackerUpdate near = tracker.update({obs(1.07, 0.3)});
  EXPECT_EQ(near.id_of_observation[0], 1u);
  const st::TrackerUpdate far = tracker.update({obs(1.2, 0.3)});
  EXPECT_EQ(far.id_of_observation[0], 2u);
  EXPECT_EQ(far.num_new_tracks, 1u);
}

TEST(StalkTracker, HeightDoesNotSeparate) {
  st::StalkTracker tracker({});
  tracker.update({obs(1.0, 0.3, 0.05)});
  EXPECT_EQ(tracker.update({obs(1.0, 0.3, 0.6)}).id_of_observation[0], 1u);  // 55 cm higher, same stalk
}

TEST(StalkTracker, GreedyNearestPairsFirst) {
  // Tracks 1 at x 1.00 and 2 at 1.10; observations 1.04 (0.04 from track 1, 0.06 from 2) and 1.01
  // (0.01 from 1, 0.09 from 2: outside the gate). Per observation in order, 1.04 would take track 1 and
  // 1.01 start a new track; globally the closest pair (1, 1.01) goes first, then (2, 1.04).
  st::StalkTracker tracker({});
  tracker.update({obs(1.0, 0.0), obs(1.1, 0.0)});
  const st::TrackerUpdate u = tracker.update({obs(1.04, 0.0), obs(1.01, 0.0)});
  EXPECT_EQ(u.id_of_observation[0], 2u);
  EXPECT_EQ(u.id_of_observation[1], 1u);
  EXPECT_EQ(u.num_new_tracks, 0u);
}

TEST(StalkTracker, AnEstablishedTrackWinsOverANearerDuplicate) {
  // Track 1 seen 5 times at x 1.00; a stray observation at 1.09 (outside its gate) starts track 2. The stalk seen
  // at 1.05 is 0.04 from track 2 and 0.05 from track 1: the more observed track 1 takes it (by distance alone the
  // duplicate would, and the plant's id would flip between the two).
  st::StalkTracker tracker({});
  for (int k = 0; k < 5; ++k) tracker.update({obs(1.0, 0.0)});
  EXPECT_EQ(tracker.update({obs(1.0, 0.0), obs(1.09, 0.0)}).id_of_observation[1], 2u);
  const st::TrackerUpdate u = tracker.update({obs(1.05, 0.0)});
  EXPECT_EQ(u.id_of_observation[0], 1u);
  EXPECT_EQ(u.num_new_tracks, 0u);
}

TEST(StalkTracker, DistanceTieGoesToTheFirstObservation) {
  // Exactly 1/16 m on either side of the track: the smaller observation index wins, the other starts
  // a track.
  st::StalkTracker tracker({});
  tracker.update({obs(1.0, 0.0)});
  const st::TrackerUpdate u = tracker.update({obs(1.0625, 0.0), obs(0.9375, 0.0)});
  EXPECT_EQ(u.id_of_observation[0], 1u);
  EXPECT_EQ(u.id_of_observation[1], 2u);
}

TEST(StalkTracker, ForgetsUnseenTracksAndNeverReusesIds) {
  st::StalkTrackerParams p;
  p.forget_after_frames = 2;
  st::StalkTracker tracker(p);
  tracker.update({obs(1.0, 0.3)});
  EXPECT_EQ(tracker.update({}).num_forgotten, 0u);  // missed 1 frame
  EXPECT_EQ(tracker.update({}).num_forgotten, 1u);  // missed 2
  EXPECT_TRUE(tracker.tracks().empty());
  EXPECT_EQ(tracker.update({obs(1.0, 0.3)}).id_of_observation[0], 2u);
}

TEST(StalkTracker, ConfirmsAfterMinObservations) {
  st::StalkTracker tracker({});
  for (int k = 0; k < 3; ++k) {
    tracker.update({obs(1.0, 0.3, 0.2, 0.02 + 0.01 * k)});
    EXPECT_EQ(tracker.tracks()[0].confirmed, k >= 2);
  }
  EXPECT_NEAR(tracker.tracks()[0].diameter_m, 0.03, 1e-15);
  EXPECT_EQ(tracker.frames(), 3);
}

TEST(StalkTracker, NonFiniteObservationsAreIgnored) {
  st::StalkTracker tracker({});
  const st::TrackerUpdate u = tracker.update({obs(std::nan(""), 0.0), obs(1.0, 0.0)});
  EXPECT_EQ(u.id_of_observation[0], 0u);
  EXPECT_EQ(u.id_of_observation[1], 1u);
  EXPECT_EQ(tracker.tracks().size(), 1u);
  EXPECT_TRUE(std::isnan(tracker.tracks()[0].diameter_m));  // no finite diameter yet
}

TEST(StalkTracker, ObservationsOfAFillDbscanResultAreTransformed) {
  st::FillDbscanResult r;
  st::Stalk s;
  s.centre_m = Vector3d(1.0, 0.5, 0.2);
  s.diameter_m = 0.02;
  s.point_indices = {0, 1, 2};
  r.stalks.push_back(s);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()).toRotationMatrix();
  T.topRightCorner<3, 1>() = Vector3d(10.0, 0.0, 0.0);
  const auto o = st::observations_of(r, T);
  ASSERT_EQ(o.size(), 1u);
  EXPECT_TRUE(o[0].centre_m.isApprox(Vector3d(9.5, 1.0, 0.2)));
  EXPECT_EQ(o[0].num_points, 3u);
  EXPECT_DOUBLE_EQ(o[0].diameter_m, 0.02);
}

namespace {

/// A planar rigid transform as a 4x4 (rotation about z by yaw, then translation).
Eigen::Matrix4d planar(double x, double y, double yaw) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  T.topRightCorner<3, 1>() = Vector3d(x, y, 0.0);
  return T;
}

Vector3d apply(const Eigen::Matrix4d& T, const Vector3d& p) { return T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>(); }

/// The old tracker's rules: no second gate, no tentative deletion, no drift correction.
st::StalkTrackerParams old_rules(double gate_m) {
  st::StalkTrackerParams p;
  p.gate_m = gate_m;
  p.tentative_max_misses = 0;
  p.reassociate_gate_m = 0.0;
  p.drift_min_matches = 0;
  return p;
}

}  // namespace

TEST(StalkTracker, AJumpPastTheGateKeepsTheIdWithTheSecondGate) {
  // One plant at x 1.0 seen 5 times; then its centre jumps 0.15 m sideways for one frame (the segmenter's pieces of
  // it changed: 0.15 > gate 0.12), then back. The old rules start a second track (an id switch there and back);
  // the second gate of 0.18 m keeps the plant's id.
  for (const bool second_gate : {false, true}) {
    st::StalkTrackerParams p = old_rules(0.12);
    if (second_gate) p.reassociate_gate_m = 0.18;
    st::StalkTracker tracker(p);
    for (int k = 0; k < 5; ++k) tracker.update({obs(1.0, 0.3)});
    const st::TrackerUpdate jump = tracker.update({obs(1.0, 0.15)});
    const st::TrackerUpdate back = tracker.update({obs(1.0, 0.3)});
    EXPECT_EQ(back.id_of_observation[0], 1u);
    if (second_gate) {
      EXPECT_EQ(jump.id_of_observation[0], 1u);
      EXPECT_EQ(jump.num_reassociated, 1u);
      EXPECT_EQ(tracker.tracks().size(), 1u);
    } else {
      EXPECT_EQ(jump.id_of_observation[0], 2u);  // the switch the second gate removes
      EXPECT_EQ(jump.num_new_tracks, 1u);
    }
  }
}

TEST(StalkTracker, AStrayTentativeTrackIsDroppedBeforeAJumpCanLandOnIt) {
  // A plant at y 0.30 seen every frame; in frame 3 a stray observation (a leaf labelled stalk) at y 0.14 starts a
  // tentative track. In frame 10 the plant's centre jumps to y 0.15: 0.15 from its track (past the 0.12 gate),
  // 0.01 from the stray one. With the old rules the stray track takes it (the plant's id flips); with
  // tentative_max_misses 3 the stray track was dropped in frame 6 and the second gate keeps the plant's id.
  for (const bool new_rules : {false, true}) {
    st::StalkTrackerParams p = old_rules(0.12);
    if (new_rules) {
      p.reassociate_gate_m = 0.18;
      p.tentative_max_misses = 3;
    }
    st::StalkTracker tracker(p);
    std::uint64_t id_at_jump = 0;
    for (int frame = 0; frame < 12; ++frame) {
      std::vector<st::StalkObservation> o{obs(1.0, frame == 10 ? 0.15 : 0.30)};
      if (frame == 3) o.push_back(obs(1.0, 0.14, 0.8));
      const st::TrackerUpdate u = tracker.update(o);
      if (frame == 3) {
        EXPECT_EQ(u.id_of_observation[1], 2u);
      }
      if (frame == 10) id_at_jump = u.id_of_observation[0];
    }
    EXPECT_EQ(id_at_jump, new_rules ? 1u : 2u);
    EXPECT_EQ(tracker.tracks().size(), new_rules ? 1u : 2u);
  }
}

TEST(StalkTracker, ConfirmedTracksAreNotDroppedAsTentative) {
  st::StalkTrackerParams p;
  p.tentative_max_misses = 2;
  st::StalkTracker tracker(p);
  for (int k = 0; k < 3; ++k) tracker.update({obs(1.0, 0.3)});  // confirmed
  tracker.update({obs(2.0, 0.3)});                               // a tentative one
  EXPECT_EQ(tracker.update({}).num_forgotten, 0u);
  EXPECT_EQ(tracker.update({}).num_forgotten, 1u);  // the tentative track, unseen 2 frames
  for (int k = 0; k < 20; ++k) tracker.update({});
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_EQ(tracker.tracks()[0].id, 1u);
}

namespace {

struct DriveResult {
  std::map<std::size_t, std::set<std::uint64_t>> ids_of_plant;
  std::map<std::uint64_t, std::set<std::size_t>> plants_of_id;
  std::size_t switches = 0;
  Eigen::Matrix4d last_T_odom_field = Eigen::Matrix4d::Identity();  ///< the odometry's error at the end
  Eigen::Matrix4d correction = Eigen::Matrix4d::Identity();
  double last_x = 0.0;  ///< the robot's true x at the end
};

/// field_row's protocol: the robot stands at `sites` sites 0.4 m apart for 20 frames each and drives from one to
/// the next in 10 frames (4 cm a frame), along two rows (plants 0.4 m apart, rows at y = +-0.3, +-2 cm across, +-4 cm
/// along); the plants 0.5-2.0 m ahead are seen, each missed with probability 0.1 a frame, centres jittered by
/// 1.5 cm at heights 0.1-0.5 m and, with probability `p_jump`, moved 0.14 m towards the robot (a partial view). The
/// odometry's yaw gains `yaw_bias_rad` every frame (a gyro bias: also while standing) and it over-reads the
/// distance driven by `scale_error`; observations are mapped into odom with it (exact at the first frame).
DriveResult drive(const st::StalkTrackerParams& p, int sites, double yaw_bias_rad, double scale_error, double p_jump,
                  unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> jitter(0.0, 0.015);
  std::uniform_real_distribution<double> u01(0.0, 1.0), along(-0.04, 0.04), across(-0.02, 0.02);
  std::vector<Vector3d> plants;
  for (int k = 0; k < 4 + sites; ++k) {
    plants.emplace_back(0.8 + 0.4 * k + along(rng), 0.3 + across(rng), 0.0);
    plants.emplace_back(0.8 + 0.4 * k + along(rng), -0.3 + across(rng), 0.0);
  }
  std::vector<double> path;  // the true robot x per frame (along the field's x, no yaw)
  for (int site = 0; site < sites; ++site) {
    for (int f = 0; f < 20; ++f) path.push_back(0.4 * site);
    if (site + 1 < sites) {
      for (int f = 1; f <= 10; ++f) path.push_back(0.4 * site + 0.04 * f);
    }
  }
  st::StalkTracker tracker(p);
  DriveResult r;
  std::map<std::size_t, std::uint64_t> last;
  double odom_x = 0.0, odom_y = 0.0, odom_yaw = 0.0;
  for (std::size_t f = 0; f < path.size(); ++f) {
    const double x = path[f];
    if (f > 0) {
      const double step = (path[f] - path[f - 1]) * (1.0 + scale_error);
      odom_x += step * std::cos(odom_yaw);
      odom_y += step * std::sin(odom_yaw);
      odom_yaw += yaw_bias_rad;
    }
    const Eigen::Matrix4d T_field_base = planar(x, 0.0, 0.0);
    const Eigen::Matrix4d T_odom_base = planar(odom_x, odom_y, odom_yaw);
    const Eigen::Matrix4d T_odom_field = T_odom_base * T_field_base.inverse();
    r.last_T_odom_field = T_odom_field;
    r.last_x = x;
    std::vector<st::StalkObservation> o;
    std::vector<std::size_t> which;
    for (std::size_t k = 0; k < plants.size(); ++k) {
      const double ahead = plants[k].x() - x;
      if (ahead < 0.5 || ahead > 2.0 || u01(rng) < 0.1) continue;
      Vector3d c = plants[k] + Vector3d(jitter(rng), jitter(rng), 0.1 + 0.4 * u01(rng));
      if (u01(rng) < p_jump) c.y() -= std::copysign(0.14, c.y());
      st::StalkObservation ob;
      ob.centre_m = apply(T_odom_field, c);
      o.push_back(ob);
      which.push_back(k);
    }
    const st::TrackerUpdate u = tracker.update(o);
    for (std::size_t i = 0; i < which.size(); ++i) {
      const std::uint64_t id = u.id_of_observation[i];
      r.ids_of_plant[which[i]].insert(id);
      r.plants_of_id[id].insert(which[i]);
      if (last.count(which[i]) != 0 && last[which[i]] != id) ++r.switches;
      last[which[i]] = id;
    }
  }
  r.correction = tracker.correction();
  return r;
}

std::size_t plants_with_one_id(const DriveResult& r) {
  return static_cast<std::size_t>(
      std::count_if(r.ids_of_plant.begin(), r.ids_of_plant.end(), [](const auto& e) { return e.second.size() == 1; }));
}

std::size_t shared_ids(const DriveResult& r) {
  return static_cast<std::size_t>(
      std::count_if(r.plants_of_id.begin(), r.plants_of_id.end(), [](const auto& e) { return e.second.size() > 1; }));
}

}  // namespace

TEST(StalkTracker, ADriftingOdometryIsCorrectedAgainstTheConfirmedStalks) {
  // field_row's protocol (10 sites, 290 frames) with an odometry whose yaw drifts 0.1 deg a frame (29 deg in all; a
  // gyro bias, as MotionFusion's 0.026 deg a frame in field_row, but 4x) and which over-reads the distance by 5 %:
  // by the end a stalk 2 m ahead is 1.9 m off. Without the correction the ids break (the control); with it every
  // plant keeps one id, no id is shared, and C undoes most of the drift: C · T_odom_field maps the field onto the
  // map (built from the first, exact frame on), and its error at a point 2 m ahead of the robot is under half the
  // uncorrected one. (Not zero: between two significant steps the tracks take in a part of the drift with their
  // running means, so the map follows it slowly.)
  const double yaw_bias = 0.1 * M_PI / 180.0;
  st::StalkTrackerParams corrected = old_rules(0.12);
  corrected.drift_min_matches = 3;
  for (unsigned seed : {1u, 2u, 3u}) {
    const DriveResult before = drive(old_rules(0.12), 10, yaw_bias, 0.05, 0.0, seed);
    const DriveResult after = drive(corrected, 10, yaw_bias, 0.05, 0.0, seed);
    EXPECT_GT(before.switches, 20u) << "seed " << seed << ": the control, an uncorrected drift must break the ids";
    EXPECT_EQ(after.switches, 0u) << "seed " << seed;
    EXPECT_EQ(plants_with_one_id(after), after.ids_of_plant.size()) << "seed " << seed;
    EXPECT_EQ(shared_ids(after), 0u) << "seed " << seed;
    const Vector3d ahead(after.last_x + 2.0, 0.3, 0.0);
    const double raw = (apply(after.last_T_odom_field, ahead) - ahead).head<2>().norm();
    const double left = (apply(Eigen::Matrix4d(after.correction * after.last_T_odom_field), ahead) - ahead).head<2>().norm();
    EXPECT_GT(raw, 1.0);
    EXPECT_LT(left, 0.5 * raw) << "seed " << seed;
  }
}

TEST(StalkTracker, ACorrectOdometryIsLeftAlone) {
  // Exact odometry, 1.5 cm centre jitter, 10 % misses: the significance test (4 standard errors, σ pooled) must not
  // let the map random-walk. The correction stays within 1 cm / 0.3 deg of the identity at the plants.
  st::StalkTrackerParams p = old_rules(0.12);
  p.drift_min_matches = 3;
  for (unsigned seed : {1u, 2u, 3u}) {
    const DriveResult r = drive(p, 10, 0.0, 0.0, 0.0, seed);
    EXPECT_EQ(r.switches, 0u);
    const Vector3d ahead(r.last_x + 2.0, 0.3, 0.0);
    EXPECT_LT((apply(r.correction, ahead) - ahead).head<2>().norm(), 0.01) << "seed " << seed;
    EXPECT_LT(std::abs(std::atan2(r.correction(1, 0), r.correction(0, 0))), 0.3 * M_PI / 180.0) << "seed " << seed;
  }
}

TEST(StalkTracker, JumpingCentresAndMissesNeverGiveTwoPlantsOneId) {
  // Every rule on (field_row's: gate 0.12, second gate 0.18, tentative tracks dropped after 3 misses, the drift
  // correction), field_row's odometry drift (0.026 deg a frame, 3 % distance), 10 % of the centres jumping 0.14 m
  // towards the robot (past the 0.12 m gate), 10 % of the plants missed a frame; 10 seeds. No id is ever given to
  // two plants (the second gate is below the 0.4 m plant spacing minus a jump); the old rules switch at almost every
  // jump (the control), the new ones keep more than 90 % of those ids (a jump in a plant's first frames, before its
  // own track has the observations to win the cascade, still starts a second track).
  st::StalkTrackerParams p;
  p.gate_m = 0.12;
  p.reassociate_gate_m = 0.18;
  std::size_t switches_new = 0, switches_old = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const DriveResult r = drive(p, 10, 0.026 * M_PI / 180.0, 0.03, 0.1, seed);
    const DriveResult o = drive(old_rules(0.12), 10, 0.026 * M_PI / 180.0, 0.03, 0.1, seed);
    EXPECT_EQ(shared_ids(r), 0u) << "seed " << seed;
    switches_new += r.switches;
    switches_old += o.switches;
  }
  EXPECT_GT(switches_old, 1000u) << "the control: jumps of 0.14 m past a 0.12 m gate switch ids under the old rules";
  EXPECT_LT(10 * switches_new, switches_old);
}

TEST(StalkTracker, InvalidParametersThrow) {
  for (auto breaker : std::vector<void (*)(st::StalkTrackerParams&)>{
           [](st::StalkTrackerParams& p) { p.gate_m = 0.0; }, [](st::StalkTrackerParams& p) { p.gate_m = std::nan(""); },
           [](st::StalkTrackerParams& p) { p.min_observations = 0; },
           [](st::StalkTrackerParams& p) { p.forget_after_frames = -1; },
           [](st::StalkTrackerParams& p) { p.tentative_max_misses = -1; },
           [](st::StalkTrackerParams& p) { p.reassociate_gate_m = 0.05; },  // not beyond gate_m
           [](st::StalkTrackerParams& p) { p.reassociate_gate_m = std::nan(""); },
           [](st::StalkTrackerParams& p) { p.drift_min_matches = -1; },
           [](st::StalkTrackerParams& p) { p.drift_min_spread_m = 0.0; },
           [](st::StalkTrackerParams& p) { p.drift_iterations = 0; },
           [](st::StalkTrackerParams& p) { p.drift_min_sigmas = -1.0; }}) {
    st::StalkTrackerParams p;
    breaker(p);
    EXPECT_THROW(st::StalkTracker{p}, st::StalksError);
  }
  EXPECT_THROW(st::StalkTracker(st::StalkTrackerParams{}, Vector3d::Zero()), st::StalksError);
}

namespace {

template <typename P>
struct RecordingBinder {
  struct Field {
    Field& min(double) { return *this; }
    Field& greater_than(double) { return *this; }
    Field& range(double, double) { return *this; }
  };
  template <typename F>
  Field field(const char* name, F P::*, const char*) {
    keys.push_back(name);
    return {};
  }
  std::vector<std::string> keys;
};

}  // namespace

TEST(StalkTracker, ParamsDescribeEveryField) {
  RecordingBinder<st::StalkTrackerParams> b;
  st::StalkTrackerParams::describe(b);
  EXPECT_EQ(b.keys, (std::vector<std::string>{"gate_m", "min_observations", "forget_after_frames", "tentative_max_misses",
                                              "reassociate_gate_m",
                                              "drift_min_matches", "drift_min_spread_m",
                                              "drift_iterations", "drift_min_sigmas"}));
}
