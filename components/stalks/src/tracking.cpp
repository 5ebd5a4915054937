// Stalk tracking across frames; the definitions are in tracking.hpp.
#include "cornfusion/stalks/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include <Eigen/Geometry>

#include "cornfusion/stalks/error.hpp"

namespace cornfusion::stalks {

void validate(const StalkTrackerParams& params) {
  auto bad = [](const std::string& what) {
    throw StalksError(StalksErrorCode::kInvalidParameter, "StalkTrackerParams." + what);
  };
  if (!(std::isfinite(params.gate_m) && params.gate_m > 0.0)) bad("gate_m: must be a finite number > 0");
  if (params.min_observations < 1) bad("min_observations: must be >= 1");
  if (params.forget_after_frames < 0) bad("forget_after_frames: must be >= 0");
  if (params.tentative_max_misses < 0) bad("tentative_max_misses: must be >= 0");
  if (!(std::isfinite(params.reassociate_gate_m) && params.reassociate_gate_m >= 0.0) ||
      (params.reassociate_gate_m > 0.0 && params.reassociate_gate_m <= params.gate_m)) {
    bad("reassociate_gate_m: must be 0 (none) or a finite number > gate_m");
  }
  if (params.drift_min_matches < 0) bad("drift_min_matches: must be >= 0");
  if (!(std::isfinite(params.drift_min_spread_m) && params.drift_min_spread_m > 0.0)) {
    bad("drift_min_spread_m: must be a finite number > 0");
  }
  if (params.drift_iterations < 1 || params.drift_iterations > 10) bad("drift_iterations: must be in [1, 10]");
  if (!(std::isfinite(params.drift_min_sigmas) && params.drift_min_sigmas >= 0.0)) {
    bad("drift_min_sigmas: must be a finite number >= 0");
  }
}

StalkTracker::StalkTracker(const StalkTrackerParams& params, const Eigen::Vector3d& up) : p_(params) {
  validate(p_);
  up_ = ground_basis(up).up;
}

double StalkTracker::distance_m(const TrackedStalk& t, const Eigen::Vector3d& centre) const {
  const Eigen::Vector3d d = t.position_m - centre;
  return (d - d.dot(up_) * up_).norm();
}

void StalkTracker::refine(TrackedStalk& tr, const Eigen::Vector3d& centre, double diameter_m) const {
  ++tr.observations;
  tr.position_m += (centre - tr.position_m) / static_cast<double>(tr.observations);
  if (std::isfinite(diameter_m)) {
    ++tr.diameter_observations;
    tr.diameter_m = tr.diameter_observations == 1
                        ? diameter_m
                        : tr.diameter_m + (diameter_m - tr.diameter_m) / static_cast<double>(tr.diameter_observations);
  }
  tr.last_frame = frame_;
  tr.confirmed = tr.observations >= p_.min_observations;
}

std::vector<StalkTracker::Pair> StalkTracker::associate(const std::vector<Eigen::Vector3d>& centres,
                                                        std::size_t* reassociated) const {
  // Candidate pairs within the gate: the more observed track first, then by distance (tracking.hpp).
  std::vector<std::tuple<int, double, std::uint64_t, std::size_t, std::size_t>> pairs;  // -obs, distance, id, obs, track
  const double wide = std::max(p_.gate_m, p_.reassociate_gate_m);
  std::vector<std::tuple<int, double, std::uint64_t, std::size_t, std::size_t>> second;  // the same, wide gate
  for (std::size_t o = 0; o < centres.size(); ++o) {
    if (!centres[o].allFinite()) continue;
    for (std::size_t t = 0; t < tracks_.size(); ++t) {
      const double d = distance_m(tracks_[t], centres[o]);
      if (d <= p_.gate_m) pairs.emplace_back(-tracks_[t].observations, d, tracks_[t].id, o, t);
      if (d <= wide) second.emplace_back(-tracks_[t].observations, d, tracks_[t].id, o, t);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> track_used(tracks_.size(), false), obs_used(centres.size(), false);
  std::vector<Pair> out;
  for (const auto& [rank, d, id, o, t] : pairs) {
    if (track_used[t] || obs_used[o]) continue;
    track_used[t] = obs_used[o] = true;
    out.push_back(Pair{t, o});
  }
  std::size_t n_second = 0;
  if (p_.reassociate_gate_m > p_.gate_m) {
    std::sort(second.begin(), second.end());
    for (const auto& [rank, d, id, o, t] : second) {
      if (track_used[t] || obs_used[o]) continue;
      track_used[t] = obs_used[o] = true;
      out.push_back(Pair{t, o});
      ++n_second;
    }
  }
  if (reassociated != nullptr) *reassociated = n_second;
  return out;
}

bool StalkTracker::drift_step(const std::vector<Eigen::Vector3d>& centres, const std::vector<Pair>& pairs,
                              Eigen::Matrix4d* D, std::size_t* used) {
  // Planar coordinates in a right-handed basis (e1, e2, up).
  const GroundBasis b = ground_basis(up_);
  const Eigen::Vector3d e1 = b.e1, e2 = up_.cross(e1).normalized();
  std::vector<Eigen::Vector2d> src, dst;  // corrected observation, track position
  for (const Pair& pr : pairs) {
    const TrackedStalk& t = tracks_[pr.track];
    if (!t.confirmed) continue;
    const Eigen::Vector3d& c = centres[pr.obs];
    const Eigen::Vector3d& a = t.position_m;
    src.emplace_back(e1.dot(c), e2.dot(c));
    dst.emplace_back(e1.dot(a), e2.dot(a));
  }
  if (p_.drift_min_matches == 0 || src.size() < static_cast<std::size_t>(p_.drift_min_matches)) return false;
  // Least squares (2D Kabsch), then once more without the pairs whose residual exceeds 3x the median (at least 1 cm).
  std::vector<bool> keep(src.size(), true);
  double theta = 0.0;
  Eigen::Vector2d t2 = Eigen::Vector2d::Zero();
  std::size_t n = 0;
  for (int round = 0; round < 2; ++round) {
    Eigen::Vector2d cs = Eigen::Vector2d::Zero(), cd = Eigen::Vector2d::Zero();
    n = 0;
    for (std::size_t k = 0; k < src.size(); ++k) {
      if (!keep[k]) continue;
      cs += src[k];
      cd += dst[k];
      ++n;
    }
    if (n < static_cast<std::size_t>(std::max(1, p_.drift_min_matches))) return false;
    cs /= static_cast<double>(n);
    cd /= static_cast<double>(n);
    double spread2 = 0.0, sin_sum = 0.0, cos_sum = 0.0;
    for (std::size_t k = 0; k < src.size(); ++k) {
      if (!keep[k]) continue;
      const Eigen::Vector2d s = src[k] - cs, d = dst[k] - cd;
      spread2 += s.squaredNorm();
      sin_sum += s.x() * d.y() - s.y() * d.x();
      cos_sum += s.dot(d);
    }
    theta = 0.0;
    if (n >= 3 && std::sqrt(spread2 / static_cast<double>(n)) >= p_.drift_min_spread_m) theta = std::atan2(sin_sum, cos_sum);
    const Eigen::Matrix2d R = Eigen::Rotation2Dd(theta).toRotationMatrix();
    t2 = cd - R * cs;
    if (round == 1) {
      // Significance: the step against its standard error from the residuals (a correct odometry's steps are
      // noise and are not applied: the map would random-walk).
      double ss = 0.0;
      for (std::size_t k = 0; k < src.size(); ++k) {
        if (keep[k]) ss += (R * src[k] + t2 - dst[k]).squaredNorm();
      }
      const double nn = static_cast<double>(n);
      // σ per axis: the larger of this frame's and the one pooled over every frame's fit so far (a few pairs give a
      // poor σ of their own, too small by chance, and one false step starts the map's random walk); no step before
      // 20 degrees of freedom are pooled.
      const double dof = std::max(0.0, 2.0 * nn - 3.0);
      residual_ss_ += ss;
      residual_dof_ += dof;
      if (residual_dof_ < 20.0) return false;
      const double sigma = std::sqrt(std::max(residual_ss_ / residual_dof_, dof > 0.0 ? ss / dof : 0.0));
      const double se_t = sigma / std::sqrt(nn);
      const double spread = std::sqrt(spread2 / nn);
      // The translation at the pairs' centroid (rotation about it) and the rotation.
      const Eigen::Vector2d t_centroid = R * cs + t2 - cs;
      const bool significant = t_centroid.norm() > p_.drift_min_sigmas * se_t ||
                               (theta != 0.0 && std::abs(theta) * spread > p_.drift_min_sigmas * se_t);
      if (!significant) return false;
      break;
    }
    std::vector<double> res;
    for (std::size_t k = 0; k < src.size(); ++k) res.push_back((R * src[k] + t2 - dst[k]).norm());
    std::vector<double> sorted = res;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double limit = std::max(0.025, 3.0 * sorted[sorted.size() / 2]);
    for (std::size_t k = 0; k < src.size(); ++k) keep[k] = res[k] <= limit;
  }
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = Eigen::AngleAxisd(theta, up_).toRotationMatrix();
  M.topRightCorner<3, 1>() = e1 * t2.x() + e2 * t2.y();
  *D = M;
  *used = n;
  return true;
}

TrackerUpdate StalkTracker::update(const std::vector<StalkObservation>& observations) {
  TrackerUpdate out;
  out.id_of_observation.assign(observations.size(), 0);
  auto apply = [](const Eigen::Matrix4d& T, const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
  };
  std::vector<Eigen::Vector3d> centres;
  centres.reserve(observations.size());
  for (const StalkObservation& ob : observations) centres.push_back(apply(correction_, ob.centre_m));
  std::vector<Pair> pairs;
  for (int round = 0;; ++round) {
    pairs = associate(centres, &out.num_reassociated);
    if (round == p_.drift_iterations) break;
    Eigen::Matrix4d D;
    std::size_t used = 0;
    if (!drift_step(centres, pairs, &D, &used)) break;
    correction_ = D * correction_;
    for (Eigen::Vector3d& c : centres) c = apply(D, c);
    out.drift_corrected = true;
    out.drift_matches = used;
  }
  std::vector<bool> obs_used(observations.size(), false);
  for (const Pair& pr : pairs) {
    refine(tracks_[pr.track], centres[pr.obs], observations[pr.obs].diameter_m);
    out.id_of_observation[pr.obs] = tracks_[pr.track].id;
    obs_used[pr.obs] = true;
  }
  for (std::size_t o = 0; o < observations.size(); ++o) {
    if (obs_used[o] || !centres[o].allFinite()) continue;
    TrackedStalk tr;
    tr.id = next_id_++;
    tr.first_frame = frame_;
    refine(tr, centres[o], observations[o].diameter_m);
    out.id_of_observation[o] = tr.id;
    tracks_.push_back(tr);
    ++out.num_new_tracks;
  }
  if (p_.forget_after_frames > 0 || p_.tentative_max_misses > 0) {
    const std::size_t before = tracks_.size();
    tracks_.erase(std::remove_if(tracks_.begin(), tracks_.end(),
                                 [&](const TrackedStalk& tr) {
                                   const std::int64_t unseen = frame_ - tr.last_frame;
                                   return (p_.forget_after_frames > 0 && unseen >= p_.forget_after_frames) ||
                                          (p_.tentative_max_misses > 0 && !tr.confirmed &&
                                           unseen >= p_.tentative_max_misses);
                                 }),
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
