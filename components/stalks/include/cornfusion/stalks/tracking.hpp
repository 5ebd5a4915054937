// Stalk identity across frames (issue 7 item 2): stalks observed per frame (fill_dbscan(), centres
// transformed into a gravity-aligned odometry frame by the caller) are associated with the tracked
// stalks by nearest neighbour with a gate, keep stable ids, and refine position and diameter as
// running means. Definitions:
//   distance(track, observation) = the horizontal distance (perpendicular to `up`) between the
//     track's position and the observation's centre (stalks are vertical-ish: heights vary with what
//     a frame sees of the stalk, the ground position does not);
//   association: greedy global nearest neighbour with a matching cascade — all pairs within gate_m,
//     the tracks observed more often first (a stalk's established track wins over a duplicate started
//     next to it by one stray observation, e.g. a leaf labelled stalk: within the gate both are the same
//     plant), then by ascending distance (ties: smaller track id, then smaller observation index), each
//     track and each observation used once; an unassociated observation starts a track with the next
//     id (ids start at 1, never reused);
//   refinement: position = mean of the associated centres; diameter = mean of the finite diameters
//     (NaN until one is finite); confirmed once observed min_observations times;
//   forgetting: a track not observed in the last forget_after_frames frames is removed (0 = never).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "cornfusion/stalks/fill_dbscan.hpp"

namespace cornfusion::stalks {

struct StalkTrackerParams {
  /// Largest horizontal distance of an observation from a track it may update [m]. Well below half
  /// the plant spacing (~0.2 m), above the centre's jitter between frames (~1-2 cm) plus odometry drift.
  double gate_m = 0.08;
  /// Observations before a track counts as confirmed.
  int min_observations = 3;
  /// Remove a track not observed for this many frames (0 = keep every track: a map of the row).
  int forget_after_frames = 0;

  template <typename B>
  static void describe(B& p) {
    using P = StalkTrackerParams;
    p.field("gate_m", &P::gate_m, "association gate, horizontal distance [m]").greater_than(0.0);
    p.field("min_observations", &P::min_observations, "observations before a stalk is confirmed").min(1);
    p.field("forget_after_frames", &P::forget_after_frames, "drop a stalk unseen this many frames (0 = never)").min(0);
  }
};

/// @throws StalksError(kInvalidParameter) naming the field.
void validate(const StalkTrackerParams& params);

struct StalkObservation {
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();  ///< in the tracking (odometry) frame
  double diameter_m = kNaN;                            ///< NaN: unknown
  std::size_t num_points = 0;
};

struct TrackedStalk {
  std::uint64_t id = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  ///< mean of the associated centres
  double diameter_m = kNaN;                              ///< mean of the finite diameters
  int observations = 0;
  int diameter_observations = 0;
  std::int64_t first_frame = 0, last_frame = 0;  ///< update() counts frames from 0
  bool confirmed = false;
};

struct TrackerUpdate {
  std::vector<std::uint64_t> id_of_observation;  ///< per observation: the track it updated or started
  std::size_t num_new_tracks = 0;
  std::size_t num_forgotten = 0;
};

class StalkTracker {
 public:
  /// @param up anti-gravity in the tracking frame (default z, as REP-105's odom).
  /// @throws StalksError as validate(), and kBadUpVector for a zero / non-finite up.
  explicit StalkTracker(const StalkTrackerParams& params, const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

  /// One frame's observations (possibly none). Non-finite centres are ignored (id 0).
  TrackerUpdate update(const std::vector<StalkObservation>& observations);

  /// The tracks, ascending id.
  const std::vector<TrackedStalk>& tracks() const noexcept { return tracks_; }
  std::int64_t frames() const noexcept { return frame_; }

 private:
  double horizontal_distance_m(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;

  StalkTrackerParams p_;
  Eigen::Vector3d up_;
  std::vector<TrackedStalk> tracks_;
  std::uint64_t next_id_ = 1;
  std::int64_t frame_ = 0;
};

/// The observations of one fill_dbscan() result, centres mapped by T_track_points (the points'
/// frame into the tracking frame).
std::vector<StalkObservation> observations_of(const FillDbscanResult& result, const Eigen::Matrix4d& T_track_points);

}  // namespace cornfusion::stalks
