// The aligned depth image and the pinhole intrinsics the metric radius and the overlap check use.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

namespace cornfusion::leaf_postprocess {

/// An aligned depth image (as the RealSense driver publishes /camera/aligned_depth_to_color/image_raw)
/// with the colour camera's intrinsics. Depth pixel (u, v) at z metres back-projects to
/// ((u - cx) z / fx, (v - cy) z / fy, z) in the camera optical frame (x right, y down, z forward).
struct DepthFrame {
  cv::Mat depth_mm;    ///< CV_16UC1, millimetres along the optical axis, 0 = no return
  double fx_px = 0.0;  ///< focal lengths [px], > 0
  double fy_px = 0.0;
  double cx_px = 0.0;  ///< principal point [px]
  double cy_px = 0.0;
};

/// Checks `depth` against an instance image of `width` x `height` pixels.
/// @throws PostprocessError kWrongDepthEncoding (not CV_16UC1, empty included), kImageSizeMismatch
///         (another size), kBadFocal (fx or fy not finite and > 0, cx or cy not finite).
void validate(const DepthFrame& depth, int width, int height);

/// Median depth [m] of the pixels of `region` (CV_8UC1, non-zero = inside, placed at `origin_px` in the
/// depth image; parts outside the image are ignored) whose depth lies in [min_m, max_m]; 0 if there are
/// none. @pre validate(depth, ...) passed.
double median_depth_m(const DepthFrame& depth, const cv::Mat& region, cv::Point origin_px, double min_m,
                      double max_m);

/// The optical-frame point [m] of pixel (u, v) at depth z_m.
Eigen::Vector3d back_project(const DepthFrame& depth, int u, int v, double z_m);

}  // namespace cornfusion::leaf_postprocess
