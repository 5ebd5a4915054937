#include "cornfusion/leaf_postprocess/depth.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "cornfusion/leaf_postprocess/error.hpp"

namespace cornfusion::leaf_postprocess {

void validate(const DepthFrame& depth, int width, int height) {
  if (depth.depth_mm.empty() || depth.depth_mm.type() != CV_16UC1) {
    throw PostprocessError(PostprocessErrorCode::kWrongDepthEncoding,
                           "depth image must be 16UC1 millimetres (CV_16UC1), got OpenCV type " +
                               std::to_string(depth.depth_mm.type()) + (depth.depth_mm.empty() ? " (empty)" : ""));
  }
  if (depth.depth_mm.cols != width || depth.depth_mm.rows != height) {
    throw PostprocessError(PostprocessErrorCode::kImageSizeMismatch,
                           "depth image is " + std::to_string(depth.depth_mm.cols) + "x" +
                               std::to_string(depth.depth_mm.rows) + ", instances are of a " + std::to_string(width) +
                               "x" + std::to_string(height) + " image");
  }
  if (!(std::isfinite(depth.fx_px) && depth.fx_px > 0.0 && std::isfinite(depth.fy_px) && depth.fy_px > 0.0) ||
      !std::isfinite(depth.cx_px) || !std::isfinite(depth.cy_px)) {
    throw PostprocessError(PostprocessErrorCode::kBadFocal, "intrinsics need finite fx, fy > 0 and a finite principal "
                                                            "point (fx " + std::to_string(depth.fx_px) + ", fy " +
                                                                std::to_string(depth.fy_px) + ")");
  }
}

double median_depth_m(const DepthFrame& depth, const cv::Mat& region, cv::Point origin_px, double min_m,
                      double max_m) {
  std::vector<uint16_t> values;
  const int lo = static_cast<int>(std::ceil(min_m * 1000.0));
  const int hi = static_cast<int>(std::floor(std::min(max_m * 1000.0, 65535.0)));
  for (int r = 0; r < region.rows; ++r) {
    const int v = origin_px.y + r;
    if (v < 0 || v >= depth.depth_mm.rows) continue;
    const uint8_t* m = region.ptr<uint8_t>(r);
    const uint16_t* d = depth.depth_mm.ptr<uint16_t>(v);
    for (int c = 0; c < region.cols; ++c) {
      const int u = origin_px.x + c;
      if (m[c] == 0 || u < 0 || u >= depth.depth_mm.cols) continue;
      if (d[u] > 0 && d[u] >= lo && d[u] <= hi) values.push_back(d[u]);
    }
  }
  if (values.empty()) return 0.0;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return static_cast<double>(*mid) * 1e-3;
}

Eigen::Vector3d back_project(const DepthFrame& depth, int u, int v, double z_m) {
  return {(u - depth.cx_px) * z_m / depth.fx_px, (v - depth.cy_px) * z_m / depth.fy_px, z_m};
}

}  // namespace cornfusion::leaf_postprocess
