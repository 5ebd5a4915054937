// Depth images as colour pictures, with an optional legend in metres.
#pragma once

#include <opencv2/core.hpp>

#include "cornfusion/viz/colormap.hpp"

namespace cornfusion::viz {

struct DepthColorOptions {
  Colormap colormap = Colormap::kTurbo;
  bool reverse = false;         ///< false: min_m gets the map's low end (TURBO: blue), max_m its high end
  bool legend = false;          ///< append a colour-bar strip on the right, labelled in metres
  int legend_width_px = 72;     ///< width of that strip (bar + labels); >= 24 when legend is on
  int legend_ticks = 5;         ///< about this many labels: min_m, max_m and round values between
                                ///< (1, 2, 5 x 10^k m apart); fewer if the image is short; >= 2
};

/// Colours a depth image. `depth` is CV_16UC1 in millimetres (0 = invalid) or CV_32FC1 in metres
/// (0, negative, NaN or infinite = invalid). Valid depths are clamped to [min_m, max_m] and mapped
/// linearly onto the colormap (colour of round(255 (d - min_m) / (max_m - min_m)), see
/// colormap_bgr()); invalid pixels are black (0, 0, 0).
/// @return CV_8UC3, B, G, R; depth.rows x (depth.cols + legend_width_px if legend, else depth.cols).
///         An empty `depth` gives an empty Mat.
/// @throws std::invalid_argument "depth_to_color: ..." for another type (named, e.g. CV_8UC1), for
///         non-finite or negative min_m, max_m <= min_m, or bad legend options.
cv::Mat depth_to_color(const cv::Mat& depth, double min_m, double max_m,
                       const DepthColorOptions& options = {});

}  // namespace cornfusion::viz
