// Stalk identity across frames (issue 7 item 2): stalks observed per frame (fill_dbscan(), centres
// transformed into a gravity-aligned odometry frame by the caller) are associated with the tracked
// stalks by nearest neighbour with a gate, keep stable ids, and refine position and diameter as
// running means. Definitions:
//   distance(track, observation) = the horizontal distance (perpendicular to `up`) between the track's
//     position and the observation's centre (stalks are vertical-ish: heights vary with what a frame sees of
//     the stalk, the ground position does not);
//   drift correction (drift_min_matches > 0): the tracker keeps a correction C, a rotation about `up` and a
//     horizontal translation, applied to every observation before association (the caller's odometry drifts,
//     the stalks do not). Per frame: associate (below) with C; if at least drift_min_matches observations
//     were associated with confirmed tracks, the step D = the planar rigid transform minimising the squared
//     horizontal residuals (track position − corrected observation) of those pairs (2D Kabsch about their
//     centroid; the rotation only with at least 3 pairs spread over drift_min_spread_m, else a translation;
//     fitted twice, the second time without the pairs whose residual exceeds 3x the median and 2.5 cm), applied
//     only if significant — D's translation at the pairs' centroid, or its rotation times their spread, longer
//     than drift_min_sigmas standard errors σ/√n (σ: the residual RMS per axis after the fit, the larger of
//     this frame's and the one pooled over all frames so far — 2n − 3 degrees of freedom a frame, no step
//     before 20 are pooled —; a correct
//     odometry's steps are noise, and applying them would let the map random-walk) —: C ← D · C, and the frame is associated again
//     with the new C (drift_iterations rounds at most);
//   association: greedy global nearest neighbour with a matching cascade — all pairs within gate_m, the
//     tracks observed more often first (a stalk's established track wins over a duplicate started next to it
//     by one stray observation, e.g. a leaf labelled stalk: within the gate both are the same plant), then by
//     ascending distance (ties: smaller track id, then smaller observation index), each track and each
//     observation used once; then (reassociate_gate_m > gate_m) the tracks still without an observation
//     take the observations still without a track within reassociate_gate_m, in the same cascade order (a
//     plant's centre that jumped past gate_m as the segmenter's pieces of it changed keeps its
//     track instead of starting a duplicate); an unassociated observation starts a track with the next id
//     (ids start at 1, never reused);
//   refinement: position = mean of the associated (corrected) centres; diameter = mean of
//     the finite diameters (NaN until one is finite); confirmed once observed min_observations times;
//   forgetting: a track not observed in the last forget_after_frames frames is removed (0 = never); a track not
//     yet confirmed, once not observed in the last tentative_max_misses frames (0 = no such rule; a stray
//     observation — a leaf labelled stalk, a stalk's centre that jumped — leaves no track behind that a plant's
//     next jump could land on).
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
  /// Remove a track not yet confirmed once it is not observed for this many frames (0 = only forget_after_frames).
  int tentative_max_misses = 3;
  /// Second gate for the tracks left without an observation [m] (0 = none; must exceed gate_m).
  double reassociate_gate_m = 0.0;
  /// Matches with confirmed tracks needed to correct the odometry drift (0 = no correction).
  int drift_min_matches = 3;
  /// Horizontal spread of the matches (RMS distance from their centroid) needed to estimate a rotation [m].
  double drift_min_spread_m = 0.3;
  /// Association + correction rounds per frame.
  int drift_iterations = 2;
  /// A correction step is applied only if it exceeds this many standard errors of its estimate.
  double drift_min_sigmas = 4.0;

  template <typename B>
  static void describe(B& p) {
    using P = StalkTrackerParams;
    p.field("gate_m", &P::gate_m, "association gate, horizontal distance [m]").greater_than(0.0);
    p.field("min_observations", &P::min_observations, "observations before a stalk is confirmed").min(1);
    p.field("forget_after_frames", &P::forget_after_frames, "drop a stalk unseen this many frames (0 = never)").min(0);
    p.field("tentative_max_misses", &P::tentative_max_misses,
            "drop a stalk not yet confirmed once unseen this many frames (0 = as forget_after_frames)").min(0);
    p.field("reassociate_gate_m", &P::reassociate_gate_m,
            "second gate for stalks left unmatched, horizontal distance (0 = none) [m]").min(0.0);
    p.field("drift_min_matches", &P::drift_min_matches,
            "matches with confirmed stalks needed to correct the odometry drift (0 = no correction)").min(0);
    p.field("drift_min_spread_m", &P::drift_min_spread_m,
            "RMS spread of those matches needed to correct the rotation too [m]").greater_than(0.0);
    p.field("drift_iterations", &P::drift_iterations, "association + drift correction rounds per frame").range(1, 10);
    p.field("drift_min_sigmas", &P::drift_min_sigmas,
            "apply a drift correction step only beyond this many standard errors of it").min(0.0);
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
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  ///< mean of the associated (corrected) centres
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
  std::size_t num_reassociated = 0;  ///< observations taken by the second gate
  std::size_t drift_matches = 0;     ///< pairs with confirmed tracks the last correction used (0: no correction)
  bool drift_corrected = false;      ///< this frame changed the correction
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
  /// The drift correction C (file comment): tracking frame as the caller gives it -> the tracks' frame (a rotation
  /// about `up` and a horizontal translation; identity until corrected). Tracks' positions are in C's target.
  const Eigen::Matrix4d& correction() const noexcept { return correction_; }

 private:
  struct Pair {
    std::size_t track = 0, obs = 0;
  };
  double distance_m(const TrackedStalk& t, const Eigen::Vector3d& centre) const;
  std::vector<Pair> associate(const std::vector<Eigen::Vector3d>& centres, std::size_t* reassociated) const;
  /// The correction step from the pairs with confirmed tracks; false if there are too few.
  bool drift_step(const std::vector<Eigen::Vector3d>& centres, const std::vector<Pair>& pairs, Eigen::Matrix4d* D,
                  std::size_t* used);
  void refine(TrackedStalk& tr, const Eigen::Vector3d& centre, double diameter_m) const;

  StalkTrackerParams p_;
  Eigen::Vector3d up_;
  Eigen::Matrix4d correction_ = Eigen::Matrix4d::Identity();
  double residual_ss_ = 0.0, residual_dof_ = 0.0;  ///< the drift fits' squared residuals, pooled
  std::vector<TrackedStalk> tracks_;
  std::uint64_t next_id_ = 1;
  std::int64_t frame_ = 0;
};

/// The observations of one fill_dbscan() result, centres mapped by T_track_points (the points'
/// frame into the tracking frame).
std::vector<StalkObservation> observations_of(const FillDbscanResult& result, const Eigen::Matrix4d& T_track_points);

}  // namespace cornfusion::stalks
