#include "cornfusion/common/camera_info.hpp"

#include <cmath>

namespace cornfusion::common {
namespace {

MessageError bad(const std::string& what) { return MessageError(MessageErrorCode::kBadIntrinsics, "CameraInfo " + what); }

std::size_t expected_coefficients(const std::string& model) {
  if (model == "plumb_bob") return 5;
  if (model == "rational_polynomial") return 8;
  if (model == "equidistant") return 4;
  return 0;
}

}  // namespace

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx_px, skew, cx_px, 0.0, fy_px, cy_px, 0.0, 0.0, 1.0;
  return k;
}

bool CameraIntrinsics::has_distortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

CameraIntrinsics intrinsics_from_camera_info(const sensor_msgs::msg::CameraInfo& msg) {
  if (msg.width() == 0 || msg.height() == 0) {
    throw bad("size is " + std::to_string(msg.width()) + "x" + std::to_string(msg.height()));
  }
  const auto& k = msg.k();
  for (double v : k) {
    if (!std::isfinite(v)) throw bad("K has a non-finite entry");
  }
  if (!(k[0] > 0.0) || !(k[4] > 0.0)) {
    throw bad("focal length must be positive (fx=" + std::to_string(k[0]) + ", fy=" + std::to_string(k[4]) + ")");
  }
  if (k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0) throw bad("K's last row must be (0, 0, 1)");
  if (k[2] < 0.0 || k[2] > msg.width() || k[5] < 0.0 || k[5] > msg.height()) {
    throw bad("principal point (" + std::to_string(k[2]) + ", " + std::to_string(k[5]) + ") is outside the image");
  }
  if (msg.binning_x() > 1 || msg.binning_y() > 1) throw bad("binning is not supported");
  const auto& roi = msg.roi();
  const bool full_roi = (roi.width() == 0 && roi.height() == 0) ||
                        (roi.x_offset() == 0 && roi.y_offset() == 0 && roi.width() == msg.width() &&
                         roi.height() == msg.height());
  if (!full_roi) throw bad("a region of interest is not supported");

  CameraIntrinsics out;
  out.width = msg.width();
  out.height = msg.height();
  out.fx_px = k[0];
  out.skew = k[1];
  out.cx_px = k[2];
  out.fy_px = k[4];
  out.cy_px = k[5];
  out.distortion_model = msg.distortion_model();
  out.distortion = msg.d();
  for (double d : out.distortion) {
    if (!std::isfinite(d)) throw bad("distortion has a non-finite coefficient");
  }
  const std::string& model = out.distortion_model;
  if (model.empty() || model == "none") {
    if (out.has_distortion()) throw bad("has distortion coefficients but no distortion_model");
  } else {
    const std::size_t n = expected_coefficients(model);
    if (n == 0) throw bad("distortion_model '" + model + "' is unknown (plumb_bob, rational_polynomial, equidistant)");
    if (out.distortion.size() != n) {
      throw bad("distortion_model '" + model + "' needs " + std::to_string(n) + " coefficients, got " +
                std::to_string(out.distortion.size()));
    }
  }
  return out;
}

sensor_msgs::msg::CameraInfo to_camera_info(const CameraIntrinsics& in, const std_msgs::msg::Header& header) {
  sensor_msgs::msg::CameraInfo msg;
  msg.header(header);
  msg.width(in.width);
  msg.height(in.height);
  msg.distortion_model(in.distortion_model.empty() ? "plumb_bob" : in.distortion_model);
  msg.d(in.distortion);
  if (in.distortion_model.empty()) msg.d(std::vector<double>(5, 0.0));
  msg.k({in.fx_px, in.skew, in.cx_px, 0.0, in.fy_px, in.cy_px, 0.0, 0.0, 1.0});
  msg.r({1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0});
  msg.p({in.fx_px, in.skew, in.cx_px, 0.0, 0.0, in.fy_px, in.cy_px, 0.0, 0.0, 0.0, 1.0, 0.0});
  return msg;
}

}  // namespace cornfusion::common
