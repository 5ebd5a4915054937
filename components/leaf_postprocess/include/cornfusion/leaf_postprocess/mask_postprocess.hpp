// Mask post-processing (paper 2.2, DESIGN §5 step 4): per instance, an opening (erode, then dilate)
// against specks — by default by reconstruction: each 8-connected blob is kept whole if any of it survives
// the opening, so a leaf is never cut where it narrows — and an optional closing against pin holes, blobs below a pixel count dropped, the
// outer contours traced, and each fitted with a polygon of at most `polygon_edges` edges.
//
// Contours trace the centres of the mask's boundary pixels (OpenCV findContours), so a polygon lies
// about 0.5 px inside the mask's pixel edges. The fit is cv::approxPolyDP (Douglas-Peucker) with the
// smallest epsilon that leaves at most polygon_edges vertices, found by bisection (fit_polygon()).
#pragma once

#include <cstddef>
#include <string>

#include "cornfusion/common/instances.hpp"

namespace cornfusion::leaf_postprocess {

using common::Contour;
using common::InstanceSet;

struct MaskPostprocessParams {
  int open_kernel_px = 3;       ///< opening: elliptic kernel diameter [px]; 0 or 1 = no opening
  bool open_by_reconstruction = true;  ///< the opening selects whole blobs (never cuts one); false = plain opening
  int close_kernel_px = 0;      ///< closing after the opening [px]; 0 or 1 = none
  int min_blob_px = 20;         ///< blobs (8-connected) with fewer pixels are dropped [px]
  int polygon_edges = 24;       ///< at most this many polygon edges per contour; 0 = no fit (raw contour)
  bool keep_largest_blob = false;  ///< one contour per instance (its largest blob) instead of all

  template <typename B>
  static void describe(B& p) {
    using P = MaskPostprocessParams;
    p.field("open_kernel_px", &P::open_kernel_px, "opening (erode, then dilate) kernel diameter [px]; 0/1 = off")
        .range(0, 63);
    p.field("open_by_reconstruction", &P::open_by_reconstruction,
            "opening by reconstruction: a blob is kept whole where any of it survives the opening (specks go, a leaf is "
            "never cut at a narrow part); false = the plain opening");
    p.field("close_kernel_px", &P::close_kernel_px, "closing (dilate, then erode) kernel diameter [px]; 0/1 = off")
        .range(0, 63);
    p.field("min_blob_px", &P::min_blob_px, "drop 8-connected blobs with fewer pixels [px]").range(0, 1000000);
    p.field("polygon_edges", &P::polygon_edges, "polygon fit: at most this many edges per contour; 0 = raw contour")
        .range(0, 100000);
    p.check("polygon_edges", [](const P& v) -> std::string {
      return v.polygon_edges == 0 || v.polygon_edges >= 3 ? "" : "must be 0 (no fit) or >= 3";
    });
    p.field("keep_largest_blob", &P::keep_largest_blob, "keep only the largest blob of each instance");
  }
};

/// @throws std::invalid_argument naming the field.
void validate(const MaskPostprocessParams& params);

struct PolygonFit {
  Contour polygon;       ///< at most max_edges vertices (unless the contour has fewer than 3 distinct points)
  double epsilon_px = 0.0;  ///< the Douglas-Peucker tolerance used (0: the contour already fitted)
};

/// The polygon of at most `max_edges` edges closest to `contour` that Douglas-Peucker gives: the smallest
/// epsilon (bisected to 1e-3 px) with approxPolyDP(contour, epsilon, closed) <= max_edges vertices.
/// A contour with <= max_edges vertices is returned unchanged (epsilon 0); so is one of < 3 vertices.
/// @pre max_edges >= 3.
PolygonFit fit_polygon(const Contour& contour, int max_edges);

struct MaskPostprocessResult {
  InstanceSet instances;            ///< same order; instances left with no blob are dropped
  std::size_t dropped_instances = 0;
  std::size_t dropped_blobs = 0;    ///< blobs below min_blob_px
};

/// Post-processes every instance of `in`. An instance's pixels are its mask (placed at its box) or,
/// without a mask, its filled contours. The output instance has the fitted contours in image pixels, the
/// cleaned mask cropped to its new, tight box, and the input's id, class, score and fragment_ids.
/// Empty `in.instances`: empty output.
/// @throws std::invalid_argument as validate(params); PostprocessError kBadBox (image size not > 0, or
///         a box not inside the image), kBadMask (a mask that is not CV_8UC1 of the box's size),
///         kBadContour (non-finite vertex or beyond kMaxCoordinatePx).
MaskPostprocessResult postprocess_masks(const InstanceSet& in, const MaskPostprocessParams& params);

}  // namespace cornfusion::leaf_postprocess
