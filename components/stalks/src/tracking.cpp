// Stalk tracking across frames; the definitions are in tracking.hpp.
#include "cornfusion/stalks/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include "cornfusion/stalks/error.hpp"

namespace cornfusion::stalks {

void validate(const StalkTrackerParams& params) {
  if (!(std::isfinite(params.gate_m) && params.gate_m > 0.0)) {
    throw StalksError(StalksErrorCode::kInvalidParameter, "StalkTrackerParams.gate_m: must be a finite number > 0");
  }
  if (params.min_observations < 1) {
    throw StalksError(StalksErrorCode::kInvalidParameter, "StalkTrackerParams.min_observations: must be >= 1");
  }
  if (params.forget_after_frames < 0) {
    throw StalksError(StalksErrorCode::kInvalidParameter, "StalkTrackerParams.forget_after_frames: must be >= 0");
  }
}

StalkTracker::StalkTracker(const StalkTrackerParams& params, const Eigen::Vector3d& up) : p_(params) {
  validate(p_);
  up_ = ground_basis(up).up;
}

double StalkTracker::horizontal_distance_m(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  const Eigen::Vector3d d = a - b;
  return (d - d.dot(up_) * up_).norm();
}

TrackerUpdate StalkTracker::update(const std::vector<StalkObservation>& observations) {
  TrackerUpdate out;
  out.id_of_observation.assign(observations.size(), 0);
  // Candidate pairs within the gate: the more observed track first, then by distance (tracking.hpp).
  std::vector<std::tuple<int, double, std::uint64_t, std::size_t, std::size_t>> pairs;  // -obs, distance, id, obs, track
  for (std::size_t o = 0; o < observations.size(); ++o) {
    if (!observations[o].centre_m.allFinite()) continue;
    for (std::size_t t = 0; t < tracks_.size(); ++t) {
      const double d = horizontal_distance_m(tracks_[t].position_m, observations[o].centre_m);
      if (d <= p_.gate_m) pairs.emplace_back(-tracks_[t].observations, d, tracks_[t].id, o, t);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> track_used(tracks_.size(), false), obs_used(observations.size(), false);
  auto refine = [&](TrackedStalk& tr, const StalkObservation& ob) {
    ++tr.observations;
    tr.position_m += (ob.centre_m - tr.position_m) / static_cast<double>(tr.observations);
    if (std::isfinite(ob.diameter_m)) {
      ++tr.diameter_observations;
      tr.diameter_m = tr.diameter_observations == 1
                          ? ob.diameter_m
                          : tr.diameter_m + (ob.diameter_m - tr.diameter_m) / static_cast<double>(tr.diameter_observations);
    }
    tr.last_frame = frame_;
    tr.confirmed = tr.observations >= p_.min_observations;
  };
  for (const auto& [rank, d, id, o, t] : pairs) {
    if (track_used[t] || obs_used[o]) continue;
    track_used[t] = obs_used[o] = true;
    refine(tracks_[t], observations[o]);
    out.id_of_observation[o] = id;
  }
  for (std::size_t o = 0; o < observations.size(); ++o) {
    if (obs_used[o] || !observations[o].centre_m.allFinite()) continue;
    TrackedStalk tr;
    tr.id = next_id_++;
    tr.position_m = observations[o].centre_m;
    tr.first_frame = frame_;
    refine(tr, observations[o]);
    out.id_of_observation[o] = tr.id;
    tracks_.push_back(tr);
    ++out.num_new_tracks;
  }
  if (p_.forget_after_frames > 0) {
    const std::size_t before = tracks_.size();
    tracks_.erase(std::remove_if(tracks_.begin(), tracks_.end(),
                                 [&](const TrackedStalk& tr) { return frame_ - tr.last_frame >= p_.forget_after_frames; }),
                  tracks_.end());
    out.num_forgotten = before - tracks_.size();
  }
  ++frame_;
  return out;
}

std::vector<StalkObservation> observations_of(const FillDbscanResult& result, const Eigen::Matrix4d& T_track_points) {
  std::vector<StalkObservation> out;
  out.reserve(result.stalks.size());
  for (const Stalk& s : result.stalks) {
    StalkObservation o;
    o.centre_m = T_track_points.topLeftCorner<3, 3>() * s.centre_m + T_track_points.topRightCorner<3, 1>();
    o.diameter_m = s.diameter_m;
    o.num_points = s.num_points();
    out.push_back(o);
  }
  return out;
}

}  // namespace cornfusion::stalks
