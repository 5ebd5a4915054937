// The pinhole camera with lens distortion that projects LiDAR points into the image (paper eq. 2) and
// back-projects depth pixels. Pixel convention (ROS / OpenCV): integer coordinates are pixel centres, the
// image covers [-0.5, width - 0.5) x [-0.5, height - 0.5).
//
//   normalised   x_n = X_C / Z_C, y_n = Y_C / Z_C                       (camera optical frame, Z forward)
//   distorted    (x_d, y_d) = D(x_n, y_n)                                (model below)
//   pixel        u = fx x_d + skew y_d + cx,  v = fy y_d + cy            (eq. 2 with fx = f/dx, fy = f/dy)
//
// Distortion models (ROS CameraInfo names; coefficient order as in CameraInfo.d):
//   none                 D = identity
//   plumb_bob            k1 k2 p1 p2 k3:   r^2 = x^2 + y^2, radial = 1 + k1 r^2 + k2 r^4 + k3 r^6,
//                        x_d = x radial + 2 p1 x y + p2 (r^2 + 2 x^2), y_d = y radial + p1 (r^2 + 2 y^2) + 2 p2 x y
//   rational_polynomial  k1 k2 p1 p2 k3 k4 k5 k6: radial = (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)
//   equidistant          k1 k2 k3 k4 (fisheye): theta = atan(r), theta_d = theta (1 + k1 t^2 + k2 t^4 + k3 t^6 + k4 t^8),
//                        (x_d, y_d) = (theta_d / r) (x, y)
// A distortion polynomial folds back beyond the image: a point far outside the field of view can land inside.
// Projection therefore first rejects normalised points beyond fov_radius() (the largest radius the image
// border undistorts to, plus 1 %); the image bounds then decide.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "cornfusion/common/camera_info.hpp"

namespace cornfusion::projection {

enum class DistortionModel { kNone, kPlumbBob, kRationalPolynomial, kEquidistant };

/// Intrinsics in pixels. Build with make_camera_model(), which validates and precomputes.
struct CameraModel {
  int width = 0;
  int height = 0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  double skew_px = 0.0;
  DistortionModel model = DistortionModel::kNone;
  std::array<double, 8> d{};  ///< coefficients in CameraInfo order, unused ones 0
  double fov_radius = 0.0;    ///< largest accepted normalised radius (infinite without distortion)

  bool operator==(const CameraModel& o) const;
  bool operator!=(const CameraModel& o) const { return !(*this == o); }
};

/// The validated camera of `intrinsics` (common::intrinsics_from_camera_info gives them from a CameraInfo).
/// @throws ProjectionError kBadIntrinsics: size 0, fx or fy not > 0 or non-finite, principal point or skew
///         non-finite, a distortion model other than "", "none", "plumb_bob" (5 coefficients),
///         "rational_polynomial" (8), "equidistant" (4), a wrong coefficient count, a non-finite coefficient, or a
///         distortion that no direction maps onto some image-border pixel (cannot be inverted there).
CameraModel make_camera_model(const common::CameraIntrinsics& intrinsics);

/// D(x_n): distorted normalised coordinates.
Eigen::Vector2d distort(const CameraModel& camera, const Eigen::Vector2d& normalised);

/// The pixel of distorted normalised coordinates.
inline Eigen::Vector2d to_pixel(const CameraModel& c, const Eigen::Vector2d& distorted) {
  return {c.fx_px * distorted.x() + c.skew_px * distorted.y() + c.cx_px, c.fy_px * distorted.y() + c.cy_px};
}

/// The normalised coordinates whose projection is `pixel_px` (the inverse of distort, Gauss-Newton from the
/// undistorted guess; converges to 1e-12 for calibrations whose distortion is monotone over the image).
Eigen::Vector2d undistort(const CameraModel& camera, const Eigen::Vector2d& pixel_px);

/// Whether a pixel position lies in the image ([-0.5, w - 0.5) x [-0.5, h - 0.5)).
inline bool in_image(const CameraModel& c, double u, double v) {
  return u >= -0.5 && v >= -0.5 && u < c.width - 0.5 && v < c.height - 0.5;
}

}  // namespace cornfusion::projection
