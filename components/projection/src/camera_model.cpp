#include "cornfusion/projection/camera_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>

#include "cornfusion/projection/errors.hpp"

namespace cornfusion::projection {
namespace {

ProjectionError bad(const std::string& what) {
  return ProjectionError(ProjectionErrorCode::kBadIntrinsics, "camera: " + what);
}

bool finite(double v) { return std::isfinite(v); }

/// Largest normalised radius the image border undistorts to (sampled every 4 px), plus 1 %.
/// @throws kBadIntrinsics where a border pixel cannot be undistorted (the model does not reach it).
double border_radius(const CameraModel& c) {
  double r = 0.0;
  const auto visit = [&](double u, double v) {
    const Eigen::Vector2d xn = undistort(c, {u, v});
    const Eigen::Vector2d back = to_pixel(c, distort(c, xn));
    if (!xn.allFinite() || (back - Eigen::Vector2d(u, v)).norm() > 1e-6) {
      throw bad("the distortion cannot be inverted at pixel (" + std::to_string(u) + ", " + std::to_string(v) +
                "): no direction projects there");
    }
    r = std::max(r, xn.norm());
  };
  const double w = c.width - 0.5, h = c.height - 0.5;
  for (double u = -0.5; u <= w; u += 4.0) {
    visit(u, -0.5);
    visit(u, h);
  }
  for (double v = -0.5; v <= h; v += 4.0) {
    visit(-0.5, v);
    visit(w, v);
  }
  visit(w, h);
  return 1.01 * r;
}

}  // namespace

const char* to_string(ProjectionErrorCode code) noexcept {
  switch (code) {
    case ProjectionErrorCode::kBadIntrinsics: return "bad_intrinsics";
    case ProjectionErrorCode::kBadExtrinsics: return "bad_extrinsics";
    case ProjectionErrorCode::kDepthMismatch: return "depth_mismatch";
    case ProjectionErrorCode::kInstanceMismatch: return "instance_mismatch";
    case ProjectionErrorCode::kBadParameter: return "bad_parameter";
  }
  return "bad_parameter";
}

bool CameraModel::operator==(const CameraModel& o) const {
  return width == o.width && height == o.height && fx_px == o.fx_px && fy_px == o.fy_px && cx_px == o.cx_px &&
         cy_px == o.cy_px && skew_px == o.skew_px && model == o.model && d == o.d;
}

CameraModel make_camera_model(const common::CameraIntrinsics& in) {
  if (in.width == 0 || in.height == 0 || in.width > 100000 || in.height > 100000) {
    throw bad("size " + std::to_string(in.width) + "x" + std::to_string(in.height));
  }
  if (!finite(in.fx_px) || !finite(in.fy_px) || !(in.fx_px > 0.0) || !(in.fy_px > 0.0)) {
    throw bad("focal length must be positive and finite (fx=" + std::to_string(in.fx_px) +
              ", fy=" + std::to_string(in.fy_px) + ")");
  }
  if (!finite(in.cx_px) || !finite(in.cy_px) || !finite(in.skew)) throw bad("principal point or skew not finite");
  CameraModel c;
  c.width = static_cast<int>(in.width);
  c.height = static_cast<int>(in.height);
  c.fx_px = in.fx_px;
  c.fy_px = in.fy_px;
  c.cx_px = in.cx_px;
  c.cy_px = in.cy_px;
  c.skew_px = in.skew;
  std::size_t n = 0;
  const std::string& m = in.distortion_model;
  if (m.empty() || m == "none") {
    c.model = DistortionModel::kNone;
    n = in.distortion.size();  // all must be zero
  } else if (m == "plumb_bob") {
    c.model = DistortionModel::kPlumbBob;
    n = 5;
  } else if (m == "rational_polynomial") {
    c.model = DistortionModel::kRationalPolynomial;
    n = 8;
  } else if (m == "equidistant") {
    c.model = DistortionModel::kEquidistant;
    n = 4;
  } else {
    throw bad("unknown distortion model '" + m + "'");
  }
  if (c.model != DistortionModel::kNone && in.distortion.size() != n) {
    throw bad("distortion model '" + m + "' needs " + std::to_string(n) + " coefficients, got " +
              std::to_string(in.distortion.size()));
  }
  for (std::size_t i = 0; i < in.distortion.size(); ++i) {
    if (!finite(in.distortion[i])) throw bad("non-finite distortion coefficient");
    if (c.model == DistortionModel::kNone) {
      if (in.distortion[i] != 0.0) throw bad("distortion coefficients without a distortion model");
    } else {
      c.d[i] = in.distortion[i];
    }
  }
  const bool any = std::any_of(c.d.begin(), c.d.end(), [](double v) { return v != 0.0; });
  if (!any && c.model != DistortionModel::kEquidistant) c.model = DistortionModel::kNone;
  c.fov_radius = c.model == DistortionModel::kNone ? std::numeric_limits<double>::infinity() : border_radius(c);
  return c;
}

Eigen::Vector2d distort(const CameraModel& c, const Eigen::Vector2d& p) {
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const auto& d = c.d;
  switch (c.model) {
    case DistortionModel::kNone: return p;
    case DistortionModel::kPlumbBob:
    case DistortionModel::kRationalPolynomial: {
      double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
      if (c.model == DistortionModel::kRationalPolynomial) radial /= 1.0 + r2 * (d[5] + r2 * (d[6] + r2 * d[7]));
      const double xy2 = 2.0 * x * y;
      return {x * radial + d[2] * xy2 + d[3] * (r2 + 2.0 * x * x), y * radial + d[2] * (r2 + 2.0 * y * y) + d[3] * xy2};
    }
    case DistortionModel::kEquidistant: {
      const double r = std::sqrt(r2);
      if (r < 1e-12) return p;
      const double t = std::atan(r), t2 = t * t;
      const double td = t * (1.0 + t2 * (d[0] + t2 * (d[1] + t2 * (d[2] + t2 * d[3]))));
      return p * (td / r);
    }
  }
  return p;
}

Eigen::Vector2d undistort(const CameraModel& c, const Eigen::Vector2d& px) {
  // Distorted normalised coordinates from the pixel (inverse of to_pixel).
  const double yd = (px.y() - c.cy_px) / c.fy_px;
  const double xd = (px.x() - c.cx_px - c.skew_px * yd) / c.fx_px;
  const Eigen::Vector2d target(xd, yd);
  if (c.model == DistortionModel::kNone) return target;
  Eigen::Vector2d x = target;
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d f = distort(c, x) - target;
    if (f.norm() < 1e-14) break;
    // Jacobian by central differences (the models are smooth; h relative to the point's scale).
    const double h = 1e-7 * std::max(1.0, x.norm());
    Eigen::Matrix2d J;
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d e = Eigen::Vector2d::Zero();
      e[k] = h;
      J.col(k) = (distort(c, x + e) - distort(c, x - e)) / (2.0 * h);
    }
    const Eigen::Vector2d step = J.partialPivLu().solve(f);
    if (!step.allFinite()) break;
    x -= step;
  }
  return x;
}

}  // namespace cornfusion::projection
