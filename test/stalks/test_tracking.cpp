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

TEST(StalkTracker, InvalidParametersThrow) {
  for (auto breaker : std::vector<void (*)(st::StalkTrackerParams&)>{
           [](st::StalkTrackerParams& p) { p.gate_m = 0.0; }, [](st::StalkTrackerParams& p) { p.gate_m = std::nan(""); },
           [](st::StalkTrackerParams& p) { p.min_observations = 0; },
           [](st::StalkTrackerParams& p) { p.forget_after_frames = -1; }}) {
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
  EXPECT_EQ(b.keys, (std::vector<std::string>{"gate_m", "min_observations", "forget_after_frames"}));
}
