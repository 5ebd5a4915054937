// The object-level noise model (fusion mode "object_noise_model"; docs/algorithms/fusion.md "Object-level
// noise model"): what is fused per object is each sensor's MEAN over the object's points, so the weights
// should be the inverse variances of those means, not of single points.
//
// Depth camera (depth_object_sigma_m): per pixel sigma = k z^2 (depth_k_per_m, z = the object's range), a
// share rho (depth_correlated_fraction) of its variance correlated over patches of ~theta_c
// (depth_correlation_rad: stereo matching errors come in patches, the "waviness" on a flat wall), so the
// mean over n points covering N patches has
//     sigma_D,obj^2 = (k z^2)^2 (rho / N + (1 - rho) / n),
// N = the number of theta_c x theta_c cells of the normalised image plane (x/z, y/z in F, z the viewing axis)
// its points occupy: pixels, and so patches of pixels, are even there.
// LiDAR (lidar_object_sigma_m): its object error hardly averages over its points (a fixed bias per laser,
// one to three scan lines across a leaf, where those lines cross the surface), and no per-point model knows
// it. It is measured instead, from the object's disagreement with the depth camera on the same frames:
//     delta = (mean of the LiDAR points - mean of the depth points) . u,   u = the depth centroid's direction,
// free of the robot's motion (both sensors see the object at the same time). With independent errors
// E[delta^2] = MSE_L + sigma_D,obj^2, so over the object's last frames
//     sigma_L,obj^2 = max(mean(delta^2 - sigma_D,obj^2), sigma_L^2 / n_L)
// (the floor: its per-point noise averaged over its n_L points), and sigma_L (the per-point TM16 model, no
// averaging) while the object has fewer than min_frames frames of history.
// ObjectHistory follows objects from frame to frame without relying on their instance ids (a detector's ids
// change every frame): each track's centroid (the mean of its last one and its object's new one, against the
// jitter of a segmentation's centroid) is moved by the frame's motion T_prev_curr and paired with the nearest
// object of the new frame within association_gate_m, one to one, nearest pairs first.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cornfusion/fusion/confidence_fusion.hpp"

namespace cornfusion::fusion {

/// sigma_D,obj [m] of the mean of `depth_points` (see the file comment); NaN without a finite point.
/// Non-finite points are skipped. Uses depth_k_per_m, depth_correlated_fraction, depth_correlation_rad.
double depth_object_sigma_m(const std::vector<Eigen::Vector3d>& depth_points, const FusionWeightsParams& params);

struct ObjectHistoryParams {
  int window_frames = 10;             ///< frames of an object's disagreement history used
  int min_frames = 3;                 ///< fewer frames: the LiDAR's per-point sigma
  double association_gate_m = 0.05;   ///< largest centroid distance of a track and an object [m]
  int max_missed_frames = 5;          ///< a track not seen for more frames is forgotten
};

/// What one object of a frame gives the history.
struct ObjectObservation {
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Constant(kNaN);  ///< depth centroid in F (else LiDAR's); NaN: none
  double delta_m = kNaN;          ///< LiDAR minus depth mean along the viewing direction; NaN: not both sensors
  double depth_sigma_m = kNaN;    ///< sigma_D,obj of this frame
};

/// The object's history after this frame was added.
struct ObjectHistoryStats {
  uint64_t track = 0;             ///< 1, 2, ... ; 0: the observation had no centroid (not followed)
  std::size_t frames = 0;         ///< frames with a delta in the window (this one included)
  double lidar_mse_m2 = kNaN;     ///< mean(delta^2 - sigma_D,obj^2) over them (may be < 0); NaN for 0 frames
};

class ObjectHistory {
 public:
  /// @throws std::invalid_argument for window_frames < 1, min_frames < 1, a gate not > 0 or max_missed < 0.
  explicit ObjectHistory(ObjectHistoryParams params = {});

  /// Pairs this frame's objects with the tracks (moved by T_prev_curr: a point p of this frame is
  /// T_prev_curr * p in the previous one), appends their deltas, returns one result per observation.
  std::vector<ObjectHistoryStats> update(const std::vector<ObjectObservation>& objects,
                                         const Eigen::Isometry3d& T_prev_curr);
  void reset();
  std::size_t num_tracks() const noexcept { return tracks_.size(); }

 private:
  struct Sample {
    double delta_m, depth_sigma_m;
  };
  struct Track {
    uint64_t id = 0;
    Eigen::Vector3d centroid_m = Eigen::Vector3d::Constant(kNaN);  ///< smoothed, in the last update's frame
    int missed = 0;
    std::deque<Sample> samples;
  };
  ObjectHistoryParams params_;
  std::vector<Track> tracks_;
  uint64_t next_id_ = 1;
};

/// sigma_L,obj [m] from the object's history (see the file comment): the per-point sigma at range_m
/// while stats.frames < min_frames, else sqrt(max(lidar_mse, sigma_L^2 / num_lidar_points)).
double lidar_object_sigma_m(const ObjectHistoryStats& stats, double range_m, std::size_t num_lidar_points,
                            int min_frames, const FusionWeightsParams& params);

}  // namespace cornfusion::fusion
