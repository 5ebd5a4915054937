// Registration of one sensor's object points of frame t (source) against frame t-1 (target) with
// the normal distributions transform (DESIGN §5 step 9, paper eqs. 4-13; docs/algorithms/fusion.md).
//
// Target: a voxel grid of edge resolution_m (voxel (i, j, k) = floor(x / resolution_m) per axis);
// per voxel with >= min_points_per_voxel points the mean q (eq. 5) and covariance C (eq. 6, 1/(n-1)).
// Regularisation rule (degenerate C: points on a plane or a line, LiDAR rings): eigenvalues below
// covariance_eigen_ratio * (largest eigenvalue) are raised to it; a voxel whose largest eigenvalue
// is <= (1e-6 * resolution_m)^2 (all points coincide) is dropped.
// Score (minimised): s(p) = -sum_k sum_{voxels v near T(p,u_k)} a exp(-b/2 x^T C_v^-1 x), x = T(p,u_k) - q_v;
//   score "gaussian": a = b = 1, eq. 9 with the normalising constant dropped, exactly what eqs. 11-12
//   differentiate; "magnusson": a = -d1, b = d2 from outlier_ratio (Magnusson 2009, eq. 6.8, as PCL).
//   "near": neighbour_voxels "single" = the voxel containing the point (the paper), "direct7" = it and
//   its 6 face neighbours, "direct27" = its 3x3x3 block.
// Optimiser: Levenberg-Marquardt on p (pose6.hpp), lm_variant
//   "corrected" (default): (H + lambda I) dp = -g (eq. 10) with lambda a damping; gain ratio
//     rho = (s(p) - s(p + dp)) / (-(g^T dp + dp^T H dp / 2)) (actual over the quadratic model's predicted
//     decrease); rho <= 0.25: lambda *= 2, rho > 0.75: lambda /= 2.
//   "paper_literal": rho as eq. 13 prints it, (s(p + dp) - s(p)) / (g^T dp), and lambda halved when
//     rho <= 0.25, doubled when rho >= 0.75 (the paper's direction).
//   Both: a step that does not decrease s is rejected (paper_literal: lambda then ends doubled, else
//   the same step would repeat); if H + lambda I is not positive definite lambda is doubled until it
//   is. lambda starts at lambda_initial_scale * max|H_ii|.
//   Converged when a proposed step is below both tolerances (translation, rotation) or |g|_inf is 0,
//   and the final H has no eigenvalue below -degeneracy_ratio * (largest): else the steps shrank at
//   a point that is not a minimum (kNotConverged). An eigenvalue within +-degeneracy_ratio * (largest)
//   of 0: kDegenerate (the score is flat along that direction).
// Frames: T_target_source maps source points (frame t) into the target frame (t-1): for object
// points of a sensor between two frames it is the sensor's motion T_prev_curr.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cornfusion/fusion/pose6.hpp"

namespace cornfusion::fusion {

/// Every knob of the registration, ours and PCL's (method), flat so a parameter file sets it by name.
struct RegistrationParams {
  std::string method = "ndt_lm";           ///< "ndt_lm" (ours) | "pcl_ndt" (pcl::NormalDistributionsTransform)
  double resolution_m = 0.1;                ///< NDT voxel edge [m] (object point sets; whole scans: metres)
  int min_points_per_voxel = 6;             ///< a voxel's Gaussian needs this many points (>= 4 for 3D)
  double covariance_eigen_ratio = 0.01;     ///< eigenvalue floor relative to the largest
  std::string score = "gaussian";           ///< "gaussian" (eqs. 9, 11, 12) | "magnusson"
  double outlier_ratio = 0.55;              ///< magnusson score and pcl_ndt: expected outlier fraction
  std::string neighbour_voxels = "direct7"; ///< "single" | "direct7" | "direct27" (ndt_lm)
  std::string lm_variant = "corrected";     ///< "corrected" | "paper_literal" (ndt_lm)
  int max_iterations = 50;                  ///< LM iterations (each solve counts, accepted or not)
  double lambda_initial_scale = 1e-3;       ///< lambda_0 = this * max|H_ii| (ndt_lm)
  double translation_tolerance_m = 1e-5;    ///< converged when a step moves less (and rotates less)
  double rotation_tolerance_rad = 1e-6;
  double pcl_step_size_m = 0.1;             ///< pcl_ndt: More-Thuente maximum step length [m]
  int min_source_points = 10;               ///< fewer valid source points: too_few_points
  int min_target_voxels = 1;                ///< fewer usable target voxels: too_few_points
  double degeneracy_ratio = 1e-7;           ///< min/max eigenvalue of the final H below this: degenerate (ndt_lm)

  template <typename B>
  static void describe(B& p) {
    using P = RegistrationParams;
    p.field("method", &P::method, "registration: ours (NDT, Levenberg-Marquardt) or PCL's NDT (Newton, More-Thuente)")
        .choices({"ndt_lm", "pcl_ndt"});
    p.field("resolution_m", &P::resolution_m, "NDT voxel edge [m]").greater_than(0.0).max(100.0);
    p.field("min_points_per_voxel", &P::min_points_per_voxel, "points a voxel needs for its Gaussian").range(4, 1000000);
    p.field("covariance_eigen_ratio", &P::covariance_eigen_ratio,
            "covariance eigenvalues are raised to at least this fraction of the largest").greater_than(0.0).max(1.0);
    p.field("score", &P::score, "score per point: the paper's Gaussian or Magnusson's Gaussian + outlier mixture")
        .choices({"gaussian", "magnusson"});
    p.field("outlier_ratio", &P::outlier_ratio, "expected outlier fraction (magnusson score, pcl_ndt)")
        .greater_than(0.0).less_than(1.0);
    p.field("neighbour_voxels", &P::neighbour_voxels, "voxels scored per point: its own, +6 face neighbours, 3x3x3")
        .choices({"single", "direct7", "direct27"});
    p.field("lm_variant", &P::lm_variant, "damping rule: corrected, or the paper's eq. 13 and lambda direction")
        .choices({"corrected", "paper_literal"});
    p.field("max_iterations", &P::max_iterations, "iterations before giving up").range(1, 10000);
    p.field("lambda_initial_scale", &P::lambda_initial_scale, "initial damping relative to max |H_ii|").greater_than(0.0).max(1e6);
    p.field("translation_tolerance_m", &P::translation_tolerance_m, "converged when a step moves less [m]")
        .greater_than(0.0).max(1.0);
    p.field("rotation_tolerance_rad", &P::rotation_tolerance_rad, "and rotates less [rad]").greater_than(0.0).max(1.0);
    p.field("pcl_step_size_m", &P::pcl_step_size_m, "pcl_ndt: maximum line-search step [m]").greater_than(0.0).max(100.0);
    p.field("min_source_points", &P::min_source_points, "fewer valid source points: too_few_points").range(1, 100000000);
    p.field("min_target_voxels", &P::min_target_voxels, "fewer usable target voxels: too_few_points").range(1, 100000000);
    p.field("degeneracy_ratio", &P::degeneracy_ratio, "final Hessian eigenvalue ratio below this: degenerate")
        .range(0.0, 1.0);
  }
};

/// @throws std::invalid_argument naming the field when a declaration of describe() is violated.
void validate(const RegistrationParams& params);

enum class RegistrationStatus {
  kOk,             ///< converged
  kNotConverged,   ///< max_iterations reached, or stopped off a minimum; the transform is the last estimate
  kTooFewPoints,   ///< fewer than min_source_points valid source points or min_target_voxels voxels
  kNoOverlap,      ///< no source point scores against any target voxel at the initial guess
  kDegenerate,     ///< converged, but the score is flat along some direction (e.g. points on a line)
};
/// "ok", "not_converged", "too_few_points", "no_overlap", "degenerate" (diagnostic counter names).
const char* to_string(RegistrationStatus status) noexcept;

struct RegistrationResult {
  RegistrationStatus status = RegistrationStatus::kTooFewPoints;
  bool converged = false;               ///< status is kOk or kDegenerate
  int iterations = 0;
  double score = 0.0;                   ///< final s(p) (ndt_lm) / PCL's transformation probability x -n (pcl_ndt)
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  Pose6 pose = Pose6::Zero();           ///< of T_target_source
  std::size_t num_source_points = 0;    ///< valid (finite) source points
  std::size_t num_scored_points = 0;    ///< of them, scored against >= 1 voxel at the final pose
  std::size_t num_target_voxels = 0;    ///< usable Gaussians
  std::size_t num_non_finite = 0;       ///< skipped points, source and target (target: also out of the grid's range)
  double final_lambda = 0.0;            ///< ndt_lm
  std::string message;                  ///< why, for a failure; empty when ok
};

/// The per-voxel Gaussians of a target cloud: built once per frame, reused as the next target.
class NdtTarget {
 public:
  struct Cell {
    Eigen::Vector3d mean_m;
    Eigen::Matrix3d covariance_m2;      ///< regularised
    Eigen::Matrix3d inverse_covariance;
    std::size_t num_points = 0;
  };
  /// Non-finite points, and points more than 2^20 - 2 voxels from the origin on an axis, are skipped
  /// and counted (num_non_finite()). @throws std::invalid_argument as validate().
  NdtTarget(const std::vector<Eigen::Vector3d>& points_m, const RegistrationParams& params);
  ~NdtTarget();
  NdtTarget(NdtTarget&&) noexcept;
  NdtTarget& operator=(NdtTarget&&) noexcept;

  const std::vector<Cell>& cells() const noexcept;
  std::size_t num_non_finite() const noexcept;
  double resolution_m() const noexcept;
  /// Indices into cells() of the voxels scored for a point at x (neighbour rule), at most 27.
  /// x non-finite or too far from the origin: none.
  void near_cells(const Eigen::Vector3d& x_m, const std::string& neighbour_voxels, std::vector<std::size_t>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// s(p) with its gradient and Hessian (eqs. 9, 11, 12 generalised by a, b; see the file comment).
struct NdtScore {
  double score = 0.0;
  Pose6 gradient = Pose6::Zero();
  Eigen::Matrix<double, 6, 6> hessian = Eigen::Matrix<double, 6, 6>::Zero();
  std::size_t num_scored_points = 0;
};

/// Evaluates s at p for the finite points of `source_m`; derivatives only if with_derivatives.
/// Empty source: score 0, zero derivatives. @throws std::invalid_argument as validate().
NdtScore evaluate_ndt(const NdtTarget& target, const std::vector<Eigen::Vector3d>& source_m, const Pose6& p,
                      const RegistrationParams& params, bool with_derivatives);

/// NDT-LM registration of `source_m` against `target` from `guess` (T_target_source).
/// Failures are states (status, message), never exceptions.
/// @throws std::invalid_argument as validate(), or if guess is not finite.
RegistrationResult align_ndt_lm(const NdtTarget& target, const std::vector<Eigen::Vector3d>& source_m,
                                const Eigen::Isometry3d& guess, const RegistrationParams& params);

/// The registration selected by params.method: ndt_lm builds an NdtTarget and calls align_ndt_lm;
/// pcl_ndt calls align_pcl_ndt (pcl_ndt.hpp). Empty or too small input: kTooFewPoints.
/// @throws std::invalid_argument as validate(), or if guess is not finite.
RegistrationResult register_points(const std::vector<Eigen::Vector3d>& target_m,
                                   const std::vector<Eigen::Vector3d>& source_m, const Eigen::Isometry3d& guess,
                                   const RegistrationParams& params);

}  // namespace cornfusion::fusion
