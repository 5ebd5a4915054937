// Masks -> the outer contours of corn_msgs instances.
#pragma once

#include <vector>

#include <opencv2/core/mat.hpp>

#include "cornfusion/common/instances.hpp"

namespace cornfusion::segmentation {

/// The outer contours of the non-zero pixels of `mask` (CV_8UC1), as polygons through the boundary pixels'
/// centres (OpenCV CHAIN_APPROX_SIMPLE) shifted by `offset`; contours with fewer than 3 vertices (one-pixel-wide
/// lines and dots) are left out. An empty or all-zero mask gives no contours.
/// @pre mask is empty or CV_8UC1.
std::vector<common::Contour> outer_contours(const cv::Mat& mask, cv::Point offset);

}  // namespace cornfusion::segmentation
