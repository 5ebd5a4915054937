// Drawing on top of an image: blended masks, labelled polygons, text on a dark box. These modify the
// image in place, which must be CV_8UC3 in B, G, R order (colours are (B, G, R) too); text is
// OpenCV's Hershey font, ASCII only.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace cornfusion::viz {

/// image = (1 - alpha) image + alpha color where mask != 0 (mask CV_8UC1, the image's size).
/// alpha 1 paints the colour; 0 leaves the image as it is.
/// @throws std::invalid_argument "blend_mask: ..." for wrong types (named) or sizes, alpha outside [0, 1].
void blend_mask(cv::Mat& image_bgr, const cv::Mat& mask, const cv::Scalar& color_bgr, double alpha);

/// image = (1 - alpha) image + alpha overlay where `where` != 0 (CV_8UC1); an empty `where` means
/// "where the overlay is not black", which suits instance_to_color() output (id 0 is black).
/// @throws std::invalid_argument "blend_image: ..." for wrong types (named) or sizes, alpha outside [0, 1].
void blend_image(cv::Mat& image_bgr, const cv::Mat& overlay_bgr, double alpha,
                 const cv::Mat& where = cv::Mat());

struct TextStyle {
  double font_scale = 0.5;                ///< cv::FONT_HERSHEY_SIMPLEX scale (0.5: ~11 px capitals)
  int thickness_px = 1;
  cv::Scalar color_bgr{255, 255, 255};
  cv::Scalar box_bgr{0, 0, 0};
  double box_alpha = 0.65;                ///< 0: no box, 1: opaque box
  int padding_px = 3;                     ///< box margin around the text
};

/// Draws one line of text with its box's top-left corner at `top_left_px` (the box is shifted to stay
/// inside the image where it fits). Returns the box as drawn, clipped to the image (empty text: an
/// empty rect, nothing drawn).
/// @throws std::invalid_argument "draw_text: ..." for a non-CV_8UC3 image (named) or bad style.
cv::Rect draw_text(cv::Mat& image_bgr, const std::string& text, cv::Point top_left_px,
                   const TextStyle& style = {});

/// Size of the box draw_text() would draw for `text` (padding included).
cv::Size text_box_size(const std::string& text, const TextStyle& style = {});

struct PolygonStyle {
  int thickness_px = 2;      ///< outline; 0 = no outline
  double fill_alpha = 0.0;   ///< fill blended at this alpha; 0 = no fill
  bool closed = true;        ///< false: a polyline
  TextStyle label;           ///< style of the label, placed just above the polygon's bounding box
};

/// Draws a polygon with vertices in pixel coordinates (OpenCV convention: pixel centres at integer
/// coordinates; sub-pixel positions are kept, anti-aliased) and, if `label` is not empty, the label
/// above it (below its top edge when there is no room above). Fewer than 2 vertices (1 for a label
/// alone) draws nothing.
/// @throws std::invalid_argument "draw_polygon: ..." for a non-CV_8UC3 image (named), non-finite
///         vertices, negative thickness or fill_alpha outside [0, 1].
void draw_polygon(cv::Mat& image_bgr, const std::vector<cv::Point2f>& vertices_px,
                  const cv::Scalar& color_bgr, const std::string& label = {},
                  const PolygonStyle& style = {});

}  // namespace cornfusion::viz
