// Perceptual colormaps (OpenCV's 256-entry tables) as plain colours, for legends and point colours.
#pragma once

#include <opencv2/core.hpp>

namespace cornfusion::viz {

enum class Colormap {
  kTurbo,    ///< dark blue -> cyan -> green -> yellow -> red (cv::COLORMAP_TURBO); most contrast
  kViridis,  ///< dark purple -> teal -> yellow (cv::COLORMAP_VIRIDIS); monotone lightness, prints grey
};

/// The (B, G, R) colour of `map` at `t` in [0, 1]: entry round(255 t) of OpenCV's table, the same
/// colour cv::applyColorMap gives an 8-bit value of round(255 t). t is clamped to [0, 1]; NaN gives
/// the colour at 0. Thread-safe.
cv::Vec3b colormap_bgr(Colormap map, double t);

}  // namespace cornfusion::viz
