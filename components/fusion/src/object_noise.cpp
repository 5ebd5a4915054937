#include "cornfusion/fusion/object_noise.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unordered_set>

namespace cornfusion::fusion {

double depth_object_sigma_m(const std::vector<Eigen::Vector3d>& depth_points, const FusionWeightsParams& params) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  // Patches of viewing direction: cells of depth_correlation_rad on the normalised image plane (x/z, y/z), where
  // a camera's pixels — and so its patches of correlated stereo error — are even (the angle itself near the
  // axis). A point not in front of F (z <= 0) counts towards the mean but not towards the patches.
  std::unordered_set<uint64_t> cells;
  const double inv_cell = 1.0 / params.depth_correlation_rad;
  for (const auto& p : depth_points) {
    if (!p.allFinite()) continue;
    sum += p;
    ++n;
    if (!(p.z() > 0.0)) continue;
    const auto ix = static_cast<int64_t>(std::floor(p.x() / p.z() * inv_cell));
    const auto iy = static_cast<int64_t>(std::floor(p.y() / p.z() * inv_cell));
    cells.insert((static_cast<uint64_t>(ix) << 32) ^ static_cast<uint64_t>(static_cast<uint32_t>(iy)));
  }
  if (n == 0) return kNaN;
  if (cells.empty()) cells.insert(0);  // every point behind F's origin: one patch
  const double range = std::max(1e-3, (sum / static_cast<double>(n)).norm());
  const double sigma_point = params.depth_k_per_m * range * range;
  const double rho = params.depth_correlated_fraction;
  return sigma_point * std::sqrt(rho / static_cast<double>(cells.size()) + (1.0 - rho) / static_cast<double>(n));
}

double lidar_object_sigma_m(const ObjectHistoryStats& stats, double range_m, std::size_t num_lidar_points,
                            int min_frames, const FusionWeightsParams& params) {
  const double s = lidar_point_sigma_m(range_m, params);
  if (stats.frames < static_cast<std::size_t>(std::max(1, min_frames)) || !std::isfinite(stats.lidar_mse_m2)) return s;
  const double floor = s * s / static_cast<double>(std::max<std::size_t>(1, num_lidar_points));
  return std::sqrt(std::max(stats.lidar_mse_m2, floor));
}

ObjectHistory::ObjectHistory(ObjectHistoryParams params) : params_(params) {
  if (params_.window_frames < 1) throw std::invalid_argument("ObjectHistory: window_frames must be >= 1");
  if (params_.min_frames < 1) throw std::invalid_argument("ObjectHistory: min_frames must be >= 1");
  if (!(params_.association_gate_m > 0.0) || !std::isfinite(params_.association_gate_m)) {
    throw std::invalid_argument("ObjectHistory: association_gate_m must be finite and > 0");
  }
  if (params_.max_missed_frames < 0) throw std::invalid_argument("ObjectHistory: max_missed_frames must be >= 0");
}

void ObjectHistory::reset() {
  tracks_.clear();
  next_id_ = 1;
}

std::vector<ObjectHistoryStats> ObjectHistory::update(const std::vector<ObjectObservation>& objects,
                                                      const Eigen::Isometry3d& T_prev_curr) {
  // The tracks' centroids in this frame.
  const Eigen::Isometry3d T_curr_prev = T_prev_curr.inverse();
  for (auto& t : tracks_) t.centroid_m = T_curr_prev * t.centroid_m;

  // Every (track, object) pair within the gate, nearest first; each track and object used once.
  std::vector<std::tuple<double, std::size_t, std::size_t>> pairs;
  for (std::size_t o = 0; o < objects.size(); ++o) {
    if (!objects[o].centroid_m.allFinite()) continue;
    for (std::size_t t = 0; t < tracks_.size(); ++t) {
      const double d = (tracks_[t].centroid_m - objects[o].centroid_m).norm();
      if (d <= params_.association_gate_m) pairs.emplace_back(d, t, o);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<int64_t> track_of(objects.size(), -1);
  std::vector<bool> track_used(tracks_.size(), false);
  for (const auto& [d, t, o] : pairs) {
    if (track_used[t] || track_of[o] >= 0) continue;
    track_used[t] = true;
    track_of[o] = static_cast<int64_t>(t);
  }

  // Unpaired tracks age (and go after max_missed_frames); unpaired objects start tracks.
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    if (!track_used[t]) ++tracks_[t].missed;
  }
  std::vector<ObjectHistoryStats> out(objects.size());
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const ObjectObservation& ob = objects[o];
    if (!ob.centroid_m.allFinite()) continue;
    if (track_of[o] < 0) {
      Track t;
      t.id = next_id_++;
      tracks_.push_back(std::move(t));
      track_of[o] = static_cast<int64_t>(tracks_.size() - 1);
    }
    Track& t = tracks_[static_cast<std::size_t>(track_of[o])];
    // A new track starts at the object; a followed one moves half way to it (halves the centroid's jitter
    // against the gate; a steady drift of d per frame lags by d).
    t.centroid_m = t.centroid_m.hasNaN() ? ob.centroid_m : Eigen::Vector3d(0.5 * (t.centroid_m + ob.centroid_m));
    t.missed = 0;
    if (std::isfinite(ob.delta_m) && std::isfinite(ob.depth_sigma_m)) {
      t.samples.push_back({ob.delta_m, ob.depth_sigma_m});
      while (t.samples.size() > static_cast<std::size_t>(params_.window_frames)) t.samples.pop_front();
    }
    ObjectHistoryStats& s = out[o];
    s.track = t.id;
    s.frames = t.samples.size();
    if (!t.samples.empty()) {
      double sum = 0.0;
      for (const Sample& x : t.samples) sum += x.delta_m * x.delta_m - x.depth_sigma_m * x.depth_sigma_m;
      s.lidar_mse_m2 = sum / static_cast<double>(t.samples.size());
    }
  }
  tracks_.erase(std::remove_if(tracks_.begin(), tracks_.end(),
                               [&](const Track& t) { return t.missed > params_.max_missed_frames; }),
                tracks_.end());
  return out;
}

}  // namespace cornfusion::fusion
