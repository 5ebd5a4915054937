// Point-in-polygon for the contour screening (paper 2.3): which projected LiDAR points and which depth
// pixels lie in a leaf's or stalk's contour. One rule for both, so a LiDAR point and the depth pixel under it
// agree:
//   inside   the even-odd (crossing number) rule: a horizontal ray towards +x crosses the boundary an odd
//            number of times; an edge counts when exactly one of its end points lies strictly above the
//            ray's y (half-open rule: vertices on the ray are counted once);
//   boundary a point on an edge (within 1e-3 px, above float resolution) is inside: contours traced from masks run through the
//            object's own border pixels.
// Polygons are closed implicitly (last vertex -> first); fewer than 3 vertices: only boundary points; a
// polygon with a non-finite vertex contains nothing.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core/types.hpp>

namespace cornfusion::projection {

/// Whether (x, y) lies inside or on `polygon` (rules above). Empty polygon: false.
bool inside_polygon(const std::vector<cv::Point2f>& polygon, double x, double y);

/// Pixels [x_begin, x_end] (inclusive) of row y.
struct PixelSpan {
  int y = 0;
  int x_begin = 0;
  int x_end = 0;
};

/// The pixel centres (integer x, y) inside or on `polygon`, clipped to [0, width) x [0, height), as spans
/// sorted by row then x, not overlapping. Exactly the pixels for which inside_polygon() is true.
std::vector<PixelSpan> polygon_spans(const std::vector<cv::Point2f>& polygon, int width, int height);

}  // namespace cornfusion::projection
