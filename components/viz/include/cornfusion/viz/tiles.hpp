// Several images on one contact sheet with captions (the README's picture).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cornfusion/viz/overlay.hpp"

namespace cornfusion::viz {

struct Tile {
  cv::Mat image;         ///< CV_8UC3 B, G, R or CV_8UC1 grey; not empty
  std::string caption;   ///< drawn under the image; may be empty
};

struct TileOptions {
  int columns = 0;          ///< 0: ceil(sqrt(n))
  int cell_width_px = 0;    ///< every image is scaled to this width, keeping its aspect; 0: widest image
  int gap_px = 8;           ///< around and between cells
  cv::Scalar background_bgr{40, 40, 40};
  TextStyle caption{0.5, 1, cv::Scalar(235, 235, 235), cv::Scalar(0, 0, 0), 0.0, 3};
};

/// Tiles the images row by row, left to right. Scaling uses area averaging to shrink and nearest
/// neighbour to enlarge (label images stay crisp). A row is as tall as its tallest scaled image plus
/// one caption line. @return CV_8UC3, B, G, R; an empty `tiles` gives an empty Mat.
/// @throws std::invalid_argument "tile_images: ..." for an empty image, a type other than CV_8UC3 /
///         CV_8UC1 (named, with the tile's index), columns < 0, cell_width_px < 0 or gap_px < 0.
cv::Mat tile_images(const std::vector<Tile>& tiles, const TileOptions& options = {});

}  // namespace cornfusion::viz
