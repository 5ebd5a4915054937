#include "cornfusion/viz/tiles.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

#include "util.hpp"

namespace cornfusion::viz {

cv::Mat tile_images(const std::vector<Tile>& tiles, const TileOptions& options) {
  constexpr const char* kFn = "tile_images";
  if (options.columns < 0) detail::fail(kFn, "columns must be >= 0");
  if (options.cell_width_px < 0) detail::fail(kFn, "cell_width_px must be >= 0");
  if (options.gap_px < 0) detail::fail(kFn, "gap_px must be >= 0");
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const cv::Mat& img = tiles[i].image;
    if (img.empty()) detail::fail(kFn, "tile " + std::to_string(i) + " has an empty image");
    if (img.type() != CV_8UC3 && img.type() != CV_8UC1) {
      detail::fail(kFn, "tile " + std::to_string(i) + " must be CV_8UC3 (B, G, R) or CV_8UC1, got " +
                            detail::type_name(img.type()));
    }
  }
  if (tiles.empty()) return cv::Mat();

  const int n = static_cast<int>(tiles.size());
  const int columns = options.columns > 0 ? std::min(options.columns, n)
                                          : static_cast<int>(std::ceil(std::sqrt(static_cast<double>(n))));
  const int rows = (n + columns - 1) / columns;
  int cell_w = options.cell_width_px;
  if (cell_w == 0) {
    for (const Tile& t : tiles) cell_w = std::max(cell_w, t.image.cols);
  }

  // Scale every image to the cell width.
  std::vector<cv::Mat> scaled(tiles.size());
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    cv::Mat bgr;
    if (tiles[i].image.type() == CV_8UC1) {
      cv::cvtColor(tiles[i].image, bgr, cv::COLOR_GRAY2BGR);
    } else {
      bgr = tiles[i].image;
    }
    const double s = static_cast<double>(cell_w) / bgr.cols;
    const int h = std::max(1, static_cast<int>(std::lround(bgr.rows * s)));
    if (bgr.cols == cell_w) {
      scaled[i] = bgr;
    } else {
      cv::resize(bgr, scaled[i], cv::Size(cell_w, h), 0.0, 0.0, s < 1.0 ? cv::INTER_AREA : cv::INTER_NEAREST);
    }
  }
  bool any_caption = false;
  for (const Tile& t : tiles) any_caption = any_caption || !t.caption.empty();
  const int caption_h = any_caption ? text_box_size("Ag", options.caption).height : 0;

  std::vector<int> row_h(static_cast<std::size_t>(rows), 0);
  for (int i = 0; i < n; ++i) {
    auto& h = row_h[static_cast<std::size_t>(i / columns)];
    h = std::max(h, scaled[static_cast<std::size_t>(i)].rows + caption_h);
  }
  const int gap = options.gap_px;
  int total_h = gap;
  for (int h : row_h) total_h += h + gap;
  const int total_w = gap + columns * (cell_w + gap);
  cv::Mat sheet(total_h, total_w, CV_8UC3, options.background_bgr);

  int y = gap;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      const int i = r * columns + c;
      if (i >= n) break;
      const cv::Mat& img = scaled[static_cast<std::size_t>(i)];
      const int x = gap + c * (cell_w + gap);
      img.copyTo(sheet(cv::Rect(x, y, img.cols, img.rows)));
      const std::string& caption = tiles[static_cast<std::size_t>(i)].caption;
      if (!caption.empty()) {
        cv::Mat cell = sheet(cv::Rect(x, y + img.rows, cell_w, caption_h));
        draw_text(cell, caption, {0, 0}, options.caption);
      }
    }
    y += row_h[static_cast<std::size_t>(r)] + gap;
  }
  return sheet;
}

}  // namespace cornfusion::viz
