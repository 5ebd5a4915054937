// Channel order, stated once for the whole library: every colour image that cornfusion::viz returns
// or draws on is CV_8UC3 in B, G, R order (OpenCV's own order, what cv::imwrite and cv::imshow
// expect). Colour inputs are B, G, R too, except where a ChannelOrder argument says otherwise, so an
// RgbdFrame's rgb8 image (R, G, B, ROS "rgb8") goes through to_bgr(rgb8, ChannelOrder::kRgb) first.
// Colours given as cv::Scalar / cv::Vec3b are (B, G, R) as well.
#pragma once

#include <opencv2/core.hpp>

namespace cornfusion::viz {

/// Order of the colour channels of an image handed to the library.
enum class ChannelOrder {
  kBgr,  ///< B, G, R (, A): OpenCV's order, ROS "bgr8"
  kRgb,  ///< R, G, B (, A): ROS "rgb8", the simulator's RgbdFrame::rgb8
};

/// A B, G, R copy of `image`: CV_8UC3 / CV_8UC4 are reordered from `order` (kBgr: a plain copy);
/// CV_8UC1 becomes grey CV_8UC3 (order ignored). Empty in, empty out.
/// @throws std::invalid_argument "to_bgr: ..." naming the type for any other type.
cv::Mat to_bgr(const cv::Mat& image, ChannelOrder order);

}  // namespace cornfusion::viz
