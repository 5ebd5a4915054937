// Row lines from stalk positions; the definitions are in row_fit.hpp.
#include "cornfusion/stalks/row_fit.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>

#include "cornfusion/stalks/error.hpp"

namespace cornfusion::stalks {

namespace {

/// Total least squares line through pts: centroid, unit direction with x >= 0.
void tls(const std::vector<Eigen::Vector2d>& pts, Eigen::Vector2d& centroid, Eigen::Vector2d& dir) {
  centroid = Eigen::Vector2d::Zero();
  for (const auto& p : pts) centroid += p;
  centroid /= static_cast<double>(pts.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : pts) cov += (p - centroid) * (p - centroid).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  dir = eig.eigenvectors().col(1).normalized();
  if (dir.x() < 0.0 || (dir.x() == 0.0 && dir.y() < 0.0)) dir = -dir;
}

double residual(const Eigen::Vector2d& p, const Eigen::Vector2d& c, const Eigen::Vector2d& dir) {
  const Eigen::Vector2d d = p - c;
  return std::fabs(d.x() * dir.y() - d.y() * dir.x());
}

RowLine fit_side(const std::vector<Eigen::Vector2d>& pts, const RowFitParams& params) {
  RowLine line;
  if (pts.size() < 2) {
    line.num_stalks = pts.size();
    return line;
  }
  Eigen::Vector2d c, dir;
  tls(pts, c, dir);
  std::vector<Eigen::Vector2d> kept;
  for (const auto& p : pts) {
    if (residual(p, c, dir) <= params.outlier_m) kept.push_back(p);
  }
  line.num_outliers = pts.size() - kept.size();
  line.num_stalks = kept.size();
  if (kept.size() < 2) return line;
  tls(kept, c, dir);
  double ss = 0.0;
  for (const auto& p : kept) ss += residual(p, c, dir) * residual(p, c, dir);
  line.valid = true;
  line.point_m = c;
  line.direction = dir;
  line.rms_m = std::sqrt(ss / static_cast<double>(kept.size()));
  // Signed offset of the line along the left normal n = (-dir.y, dir.x): n . c.
  line.offset_m = -dir.y() * c.x() + dir.x() * c.y();
  return line;
}

}  // namespace

void validate(const RowFitParams& params) {
  auto positive = [](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0.0)) {
      throw StalksError(StalksErrorCode::kInvalidParameter, std::string("RowFitParams.") + name + ": must be a finite number > 0");
    }
  };
  positive("row_spacing_m", params.row_spacing_m);
  positive("outlier_m", params.outlier_m);
  positive("rms_scale_m", params.rms_scale_m);
  if (params.good_stalks < 1) throw StalksError(StalksErrorCode::kInvalidParameter, "RowFitParams.good_stalks: must be >= 1");
}

RowFit fit_rows(const std::vector<Eigen::Vector3d>& stalk_positions_base_m, const RowFitParams& params) {
  validate(params);
  std::vector<Eigen::Vector2d> left, right;
  for (const auto& p : stalk_positions_base_m) {
    if (!p.head<2>().allFinite()) continue;
    if (p.y() > 0.0) left.push_back(p.head<2>());
    if (p.y() < 0.0) right.push_back(p.head<2>());
  }
  RowFit fit;
  fit.left = fit_side(left, params);
  fit.right = fit_side(right, params);
  // At a large heading the far stalks of one row cross y = 0: reassign each stalk to the nearer of
  // the two lines and refit, until the sides no longer change (at most a few rounds).
  for (int round = 0; round < 4 && fit.left.valid && fit.right.valid; ++round) {
    auto nearer_left = [&](const Eigen::Vector2d& p) {
      return residual(p, fit.left.point_m, fit.left.direction) <= residual(p, fit.right.point_m, fit.right.direction);
    };
    std::vector<Eigen::Vector2d> l2, r2;
    for (const auto& p : left) (nearer_left(p) ? l2 : r2).push_back(p);
    for (const auto& p : right) (nearer_left(p) ? l2 : r2).push_back(p);
    if (l2.size() == left.size() && r2.size() == right.size() && std::equal(l2.begin(), l2.end(), left.begin())) break;
    left = std::move(l2);
    right = std::move(r2);
    const RowLine l = fit_side(left, params), r = fit_side(right, params);
    if (!l.valid || !r.valid) break;
    fit.left = l;
    fit.right = r;
  }
  const int sides = (fit.left.valid ? 1 : 0) + (fit.right.valid ? 1 : 0);
  if (sides == 0) return fit;
  double c_centre = 0.0, rms = 0.0;
  Eigen::Vector2d dir;
  if (sides == 2) {
    c_centre = 0.5 * (fit.left.offset_m + fit.right.offset_m);
    dir = fit.left.direction + fit.right.direction;
    rms = std::max(fit.left.rms_m, fit.right.rms_m);
  } else if (fit.left.valid) {
    c_centre = fit.left.offset_m - 0.5 * params.row_spacing_m;
    dir = fit.left.direction;
    rms = fit.left.rms_m;
  } else {
    c_centre = fit.right.offset_m + 0.5 * params.row_spacing_m;
    dir = fit.right.direction;
    rms = fit.right.rms_m;
  }
  fit.valid = true;
  fit.heading_rad = std::atan2(dir.y(), dir.x());
  fit.lateral_offset_m = -c_centre;
  const double kept = static_cast<double>(fit.left.num_stalks * (fit.left.valid ? 1 : 0) +
                                          fit.right.num_stalks * (fit.right.valid ? 1 : 0));
  fit.quality = 0.5 * sides * std::min(1.0, kept / params.good_stalks) / (1.0 + (rms / params.rms_scale_m) * (rms / params.rms_scale_m));
  return fit;
}

}  // namespace cornfusion::stalks
