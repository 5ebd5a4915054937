#include "cornfusion/fusion/ndt.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "cornfusion/fusion/pcl_ndt.hpp"
#include "cornfusion/common/param_validator.hpp"
#include "voxel_key.hpp"

namespace cornfusion::fusion {

void validate(const RegistrationParams& params) { common::validate_params(params, "RegistrationParams"); }

const char* to_string(RegistrationStatus status) noexcept {
  switch (status) {
    case RegistrationStatus::kOk: return "ok";
    case RegistrationStatus::kNotConverged: return "not_converged";
    case RegistrationStatus::kTooFewPoints: return "too_few_points";
    case RegistrationStatus::kNoOverlap: return "no_overlap";
    case RegistrationStatus::kDegenerate: return "degenerate";
  }
  return "unknown";
}

// ---- target grid ---------------------------------------------------------------------------------------------

struct NdtTarget::Impl {
  double resolution_m = 1.0;
  std::vector<Cell> cells;
  std::unordered_map<uint64_t, std::size_t> by_key;
  std::size_t num_non_finite = 0;
};

NdtTarget::NdtTarget(const std::vector<Eigen::Vector3d>& points_m, const RegistrationParams& params)
    : impl_(std::make_unique<Impl>()) {
  validate(params);
  Impl& m = *impl_;
  m.resolution_m = params.resolution_m;
  std::vector<std::pair<uint64_t, std::size_t>> keyed;
  keyed.reserve(points_m.size());
  const double limit = static_cast<double>(detail::kMaxVoxelIndex - 1) * m.resolution_m;
  for (std::size_t i = 0; i < points_m.size(); ++i) {
    if (!points_m[i].allFinite() || points_m[i].cwiseAbs().maxCoeff() >= limit) {
      ++m.num_non_finite;  // unusable: non-finite, or beyond the grid's index range
      continue;
    }
    keyed.emplace_back(detail::pack(detail::voxel_index(points_m[i], m.resolution_m)), i);
  }
  std::sort(keyed.begin(), keyed.end());
  const double min_spread_m2 = std::pow(1e-6 * m.resolution_m, 2);
  for (std::size_t b = 0; b < keyed.size();) {
    std::size_t e = b;
    while (e < keyed.size() && keyed[e].first == keyed[b].first) ++e;
    const std::size_t n = e - b;
    if (n >= static_cast<std::size_t>(params.min_points_per_voxel)) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (std::size_t k = b; k < e; ++k) mean += points_m[keyed[k].second];
      mean /= static_cast<double>(n);
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for (std::size_t k = b; k < e; ++k) {
        const Eigen::Vector3d d = points_m[keyed[k].second] - mean;
        C += d * d.transpose();
      }
      C /= static_cast<double>(n - 1);  // eq. 6
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
      Eigen::Vector3d ev = es.eigenvalues();  // ascending
      if (es.info() == Eigen::Success && ev[2] > min_spread_m2) {
        const double floor = params.covariance_eigen_ratio * ev[2];
        for (int a = 0; a < 3; ++a) ev[a] = std::max(ev[a], floor);
        const Eigen::Matrix3d V = es.eigenvectors();
        Cell cell;
        cell.mean_m = mean;
        cell.covariance_m2 = V * ev.asDiagonal() * V.transpose();
        cell.inverse_covariance = V * ev.cwiseInverse().asDiagonal() * V.transpose();
        cell.num_points = n;
        m.by_key.emplace(keyed[b].first, m.cells.size());
        m.cells.push_back(cell);
      }
    }
    b = e;
  }
}

NdtTarget::~NdtTarget() = default;
NdtTarget::NdtTarget(NdtTarget&&) noexcept = default;
NdtTarget& NdtTarget::operator=(NdtTarget&&) noexcept = default;

const std::vector<NdtTarget::Cell>& NdtTarget::cells() const noexcept { return impl_->cells; }
std::size_t NdtTarget::num_non_finite() const noexcept { return impl_->num_non_finite; }
double NdtTarget::resolution_m() const noexcept { return impl_->resolution_m; }

void NdtTarget::near_cells(const Eigen::Vector3d& x_m, const std::string& neighbour_voxels,
                           std::vector<std::size_t>& out) const {
  out.clear();
  const Impl& m = *impl_;
  detail::VoxelIndex v{};
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor(x_m[a] / m.resolution_m);
    // One voxel of margin so that every neighbour index stays packable.
    if (!(std::abs(f) < static_cast<double>(detail::kMaxVoxelIndex))) return;
    v[static_cast<std::size_t>(a)] = static_cast<int64_t>(f);
  }
  auto probe = [&](int64_t dx, int64_t dy, int64_t dz) {
    const auto it = m.by_key.find(detail::pack({v[0] + dx, v[1] + dy, v[2] + dz}));
    if (it != m.by_key.end()) out.push_back(it->second);
  };
  probe(0, 0, 0);
  if (neighbour_voxels == "single") return;
  if (neighbour_voxels == "direct7") {
    for (int a = 0; a < 3; ++a) {
      for (int64_t s : {-1, 1}) probe(a == 0 ? s : 0, a == 1 ? s : 0, a == 2 ? s : 0);
    }
    return;
  }
  for (int64_t dx = -1; dx <= 1; ++dx) {
    for (int64_t dy = -1; dy <= 1; ++dy) {
      for (int64_t dz = -1; dz <= 1; ++dz) {
        if (dx != 0 || dy != 0 || dz != 0) probe(dx, dy, dz);
      }
    }
  }
}

// ---- score ---------------------------------------------------------------------------------------------------

namespace {

/// (a, b) of the per-point score a exp(-b/2 x^T C^-1 x).
std::pair<double, double> score_constants(const RegistrationParams& params) {
  if (params.score == "gaussian") return {1.0, 1.0};
  // Magnusson 2009, eq. 6.8: a mixture of the Gaussian and a uniform outlier density over a voxel,
  // approximated by a Gaussian: d1, d2 from c1 = 10 (1 - outlier_ratio), c2 = outlier_ratio / res^3.
  const double c1 = 10.0 * (1.0 - params.outlier_ratio);
  const double c2 = params.outlier_ratio / std::pow(params.resolution_m, 3);
  const double d3 = -std::log(c2);
  const double d1 = -std::log(c1 + c2) - d3;
  const double d2 = -2.0 * std::log((-std::log(c1 * std::exp(-0.5) + c2) - d3) / d1);
  return {-d1, d2};
}

/// Below exp(-kExpCut) a term is not added (it is < 1e-21 of a full match).
constexpr double kExpCut = 50.0;

}  // namespace

NdtScore evaluate_ndt(const NdtTarget& target, const std::vector<Eigen::Vector3d>& source_m, const Pose6& p,
                      const RegistrationParams& params, bool with_derivatives) {
  validate(params);
  const auto [a, b] = score_constants(params);
  const Eigen::Matrix3d R = rotation_xyz(p.tail<3>());
  const Eigen::Vector3d t = p.head<3>();
  RotationDerivatives d;
  if (with_derivatives) d = rotation_derivatives(p.tail<3>());
  const auto& cells = target.cells();

  NdtScore out;
  std::vector<std::size_t> near;
  Eigen::Matrix<double, 3, 6> J;
  J.leftCols<3>().setIdentity();
  std::array<Eigen::Vector3d, 6> h2;  // d2x/(dphi_i dphi_j) for (0,0) (0,1) (0,2) (1,1) (1,2) (2,2)
  for (const Eigen::Vector3d& u : source_m) {
    if (!u.allFinite()) continue;
    const Eigen::Vector3d xt = R * u + t;
    target.near_cells(xt, params.neighbour_voxels, near);
    if (near.empty()) continue;
    ++out.num_scored_points;
    if (with_derivatives) {
      for (int i = 0; i < 3; ++i) J.col(3 + i) = d.dR[static_cast<std::size_t>(i)] * u;
      std::size_t k = 0;
      for (std::size_t i = 0; i < 3; ++i) {
        for (std::size_t j = i; j < 3; ++j) h2[k++] = d.d2R[i][j] * u;
      }
    }
    for (std::size_t c : near) {
      const NdtTarget::Cell& cell = cells[c];
      const Eigen::Vector3d x = xt - cell.mean_m;
      const Eigen::Vector3d cx = cell.inverse_covariance * x;
      const double q = x.dot(cx);
      const double arg = 0.5 * b * q;
      if (arg > kExpCut) continue;
      const double e = std::exp(-arg);
      out.score -= a * e;
      if (!with_derivatives) continue;
      const Pose6 gv = J.transpose() * cx;  // x^T C^-1 dx/dp_i
      const double w = a * b * e;
      out.gradient += w * gv;
      Eigen::Matrix<double, 6, 6> Hk = J.transpose() * (cell.inverse_covariance * J) - b * gv * gv.transpose();
      std::size_t k = 0;
      for (int i = 0; i < 3; ++i) {
        for (int j = i; j < 3; ++j) {
          const double s2 = cx.dot(h2[k++]);
          Hk(3 + i, 3 + j) += s2;
          if (i != j) Hk(3 + j, 3 + i) += s2;
        }
      }
      out.hessian += w * Hk;
    }
  }
  return out;
}

// ---- Levenberg-Marquardt -------------------------------------------------------------------------------------

namespace {

std::size_t count_finite(const std::vector<Eigen::Vector3d>& points) {
  return static_cast<std::size_t>(
      std::count_if(points.begin(), points.end(), [](const Eigen::Vector3d& q) { return q.allFinite(); }));
}

void require_finite(const Eigen::Isometry3d& guess) {
  if (!guess.matrix().allFinite()) throw std::invalid_argument("registration: the initial guess is not finite");
}

}  // namespace

RegistrationResult align_ndt_lm(const NdtTarget& target, const std::vector<Eigen::Vector3d>& source_m,
                                const Eigen::Isometry3d& guess, const RegistrationParams& params) {
  validate(params);
  require_finite(guess);
  RegistrationResult r;
  r.T_target_source = guess;
  r.pose = to_pose6(guess);
  r.num_source_points = count_finite(source_m);
  r.num_non_finite = (source_m.size() - r.num_source_points) + target.num_non_finite();
  r.num_target_voxels = target.cells().size();
  if (r.num_source_points < static_cast<std::size_t>(params.min_source_points) ||
      r.num_target_voxels < static_cast<std::size_t>(params.min_target_voxels)) {
    r.status = RegistrationStatus::kTooFewPoints;
    r.message = std::to_string(r.num_source_points) + " source points (min " + std::to_string(params.min_source_points) +
                "), " + std::to_string(r.num_target_voxels) + " target voxels (min " +
                std::to_string(params.min_target_voxels) + ")";
    return r;
  }

  const bool literal = params.lm_variant == "paper_literal";
  Pose6 p = r.pose;
  NdtScore cur = evaluate_ndt(target, source_m, p, params, true);
  if (cur.num_scored_points == 0) {
    r.status = RegistrationStatus::kNoOverlap;
    r.message = "no source point falls near a target voxel at the initial guess";
    return r;
  }
  const double diag_max = cur.hessian.diagonal().cwiseAbs().maxCoeff();
  const double lambda_floor = 1e-12 * std::max(diag_max, 1e-300);
  double lambda = std::max(params.lambda_initial_scale * diag_max, lambda_floor);
  bool converged = false;
  int it = 0;
  while (it < params.max_iterations) {
    if (cur.gradient.cwiseAbs().maxCoeff() == 0.0) {
      converged = true;
      break;
    }
    ++it;
    // Solve (H + lambda I) dp = -g, raising lambda until the system is positive definite.
    Pose6 dp;
    for (;;) {
      const Eigen::Matrix<double, 6, 6> A = cur.hessian + lambda * Eigen::Matrix<double, 6, 6>::Identity();
      const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(A);
      if (llt.info() == Eigen::Success) {
        dp = llt.solve(-cur.gradient);
        if (dp.allFinite()) break;
      }
      lambda *= 2.0;
      if (!std::isfinite(lambda)) break;
    }
    if (!std::isfinite(lambda)) break;
    if (dp.head<3>().norm() < params.translation_tolerance_m && dp.tail<3>().norm() < params.rotation_tolerance_rad) {
      converged = true;
      break;
    }
    const double s_new = evaluate_ndt(target, source_m, p + dp, params, false).score;
    const double actual = cur.score - s_new;  // decrease
    double rho = 0.0;
    if (literal) {
      const double lin = cur.gradient.dot(dp);  // eq. 13's denominator J^T dp
      rho = lin != 0.0 ? (s_new - cur.score) / lin : 0.0;
    } else {
      const double predicted = -(cur.gradient.dot(dp) + 0.5 * dp.dot(cur.hessian * dp));
      rho = predicted > 0.0 ? actual / predicted : 0.0;
    }
    if (actual > 0.0) {
      p += dp;
      cur = evaluate_ndt(target, source_m, p, params, true);
    }
    if (literal) {
      if (rho <= 0.25) lambda *= 0.5;
      else if (rho >= 0.75) lambda *= 2.0;
      if (actual <= 0.0) lambda *= 4.0;  // a rejected step: net doubling, else the same step repeats
    } else {
      if (rho <= 0.25) lambda *= 2.0;
      else if (rho > 0.75) lambda *= 0.5;
    }
    lambda = std::max(lambda, lambda_floor);
  }

  r.iterations = it;
  r.pose = p;
  r.T_target_source = to_isometry(p);
  r.score = cur.score;
  r.num_scored_points = cur.num_scored_points;
  r.final_lambda = lambda;
  r.converged = converged;
  if (!converged) {
    r.status = RegistrationStatus::kNotConverged;
    r.message = "no convergence in " + std::to_string(it) + " iterations";
    return r;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(cur.hessian, Eigen::EigenvaluesOnly);
  const double ev_max = es.eigenvalues()[5];
  const double ev_min = es.eigenvalues()[0];
  if (ev_max > 0.0 && ev_min < -params.degeneracy_ratio * ev_max) {
    // The steps became too small (lambda too large) at a point that is not a minimum.
    r.converged = false;
    r.status = RegistrationStatus::kNotConverged;
    r.message = "stopped where the score is not at a minimum (Hessian eigenvalues " + std::to_string(ev_min) + " .. " +
                std::to_string(ev_max) + ")";
    return r;
  }
  if (!(ev_max > 0.0) || ev_min <= params.degeneracy_ratio * ev_max) {
    r.status = RegistrationStatus::kDegenerate;
    r.message = "the score is flat along a direction (Hessian eigenvalues " + std::to_string(ev_min) + " .. " +
                std::to_string(ev_max) + ")";
    return r;
  }
  r.status = RegistrationStatus::kOk;
  return r;
}

RegistrationResult register_points(const std::vector<Eigen::Vector3d>& target_m,
                                   const std::vector<Eigen::Vector3d>& source_m, const Eigen::Isometry3d& guess,
                                   const RegistrationParams& params) {
  validate(params);
  require_finite(guess);
  if (params.method == "pcl_ndt") return align_pcl_ndt(target_m, source_m, guess, params);
  const NdtTarget target(target_m, params);
  return align_ndt_lm(target, source_m, guess, params);
}

}  // namespace cornfusion::fusion
