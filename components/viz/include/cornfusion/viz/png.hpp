// Writing pictures as PNG files.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "cornfusion/viz/channels.hpp"

namespace cornfusion::viz {

/// Writes `image` as a PNG file at `path` (always PNG, whatever the extension; an existing file is
/// replaced). Types: CV_8UC3 / CV_8UC4 colour in `order` (kBgr: B, G, R (, A) as OpenCV holds it;
/// kRgb: R, G, B (, A) as in an rgb8 frame, reordered before encoding so the file shows true colours),
/// CV_8UC1 and CV_16UC1 grey (order ignored; 16-bit is kept, e.g. raw depth in mm).
/// @throws std::invalid_argument "write_png: ..." for an empty image or another type (named).
/// @throws std::runtime_error naming `path` when encoding, opening or writing fails.
void write_png(const std::string& path, const cv::Mat& image, ChannelOrder order = ChannelOrder::kBgr);

}  // namespace cornfusion::viz
