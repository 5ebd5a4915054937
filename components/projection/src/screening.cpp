#include "cornfusion/projection/screening.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/core.hpp>

#include "cornfusion/projection/errors.hpp"
#include "cornfusion/projection/polygon.hpp"

namespace cornfusion::projection {
namespace {

/// A merged leaf's mask value where no fragment covers the outline (leaf_postprocess::kGapLabel).
constexpr uint8_t kGapFillLabel = 255;

ProjectionError bad_param(const std::string& what) {
  return ProjectionError(ProjectionErrorCode::kBadParameter, "ScreeningParams." + what);
}

void in_range(double v, double lo, double hi, const char* field) {
  if (!std::isfinite(v) || v < lo || v > hi) {
    throw bad_param(std::string(field) + ": " + std::to_string(v) + " outside [" + std::to_string(lo) + ", " +
                    std::to_string(hi) + "]");
  }
}

/// The depth in metres of pixel (u, v), or 0 for no measurement.
float depth_m(const cv::Mat& depth, int u, int v, float lo, float hi) {
  float z = depth.type() == CV_16UC1 ? 0.001f * static_cast<float>(depth.at<uint16_t>(v, u)) : depth.at<float>(v, u);
  return (std::isfinite(z) && z >= lo && z <= hi && z > 0.0f) ? z : 0.0f;
}

/// The depth clustering distance of one object: max(r, min(c z^2, r_max)), z the median Z_C of its depth points.
double depth_tolerance(const std::vector<Eigen::Vector3f>& points, const ScreeningParams& p) {
  if (p.depth_cluster_tolerance_per_m2 <= 0.0 || points.empty()) return p.depth_cluster_tolerance_m;
  std::vector<float> z(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) z[k] = points[k].z();
  const auto mid = z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2);
  std::nth_element(z.begin(), mid, z.end());
  const double zm = *mid;
  return std::max(p.depth_cluster_tolerance_m, std::min(p.depth_cluster_tolerance_max_m, p.depth_cluster_tolerance_per_m2 * zm * zm));
}

/// Reduces `points` (and the parallel `index`, if given) to the main cluster; returns the cluster count.
std::size_t keep_main_cluster(std::vector<Eigen::Vector3f>& points, std::vector<uint32_t>* index, double tolerance_m,
                              std::size_t min_points, MainClusterRule rule) {
  if (points.empty()) return 0;
  ClusterOptions o;
  o.tolerance_m = tolerance_m;
  const auto clusters = euclidean_clusters(points, o);
  const int m = main_cluster(points, clusters, rule);
  if (m < 0 || clusters[static_cast<std::size_t>(m)].size() < min_points) {
    points.clear();
    if (index) index->clear();
    return clusters.size();
  }
  const auto& keep = clusters[static_cast<std::size_t>(m)];
  std::vector<Eigen::Vector3f> kept;
  std::vector<uint32_t> kept_index;
  kept.reserve(keep.size());
  for (uint32_t k : keep) {
    kept.push_back(points[k]);
    if (index) kept_index.push_back((*index)[k]);
  }
  points.swap(kept);
  if (index) index->swap(kept_index);
  return clusters.size();
}

/// Depth coverage of an object's interior: its pixels farther than `rim_px` (Chebyshev) from any pixel outside
/// its spans, taken on the stride grid; `valid` counts those with a depth measurement.
struct InteriorCoverage {
  std::size_t grid = 0;
  std::size_t valid = 0;
};

InteriorCoverage interior_coverage(const std::vector<PixelSpan>& spans, const cv::Mat& depth, int stride, int rim_px,
                                   float lo, float hi) {
  InteriorCoverage c;
  if (spans.empty()) return c;
  int x0 = spans.front().x_begin, x1 = spans.front().x_end, y0 = spans.front().y, y1 = y0;
  for (const PixelSpan& s : spans) {
    x0 = std::min(x0, s.x_begin);
    x1 = std::max(x1, s.x_end);
    y0 = std::min(y0, s.y);
    y1 = std::max(y1, s.y);
  }
  const int w = x1 - x0 + 1, h = y1 - y0 + 1;
  if (w <= 2 * rim_px || h <= 2 * rim_px) return c;
  cv::Mat in(h, w, CV_8UC1, cv::Scalar(0));
  for (const PixelSpan& s : spans) in.row(s.y - y0).colRange(s.x_begin - x0, s.x_end - x0 + 1).setTo(1);
  // Erosion by a (2 rim + 1)^2 square, separably: a row pass, then a column pass (sliding counts of outside pixels).
  cv::Mat rows(h, w, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < h; ++y) {
    const uint8_t* a = in.ptr<uint8_t>(y);
    uint8_t* b = rows.ptr<uint8_t>(y);
    int outside = 0;  // outside pixels in [x - rim, x + rim], beyond the box counting as outside
    for (int x = -rim_px; x <= rim_px; ++x) outside += (x < 0 || x >= w || !a[x]) ? 1 : 0;
    for (int x = 0; x < w; ++x) {
      b[x] = outside == 0 ? 1 : 0;
      const int leave = x - rim_px, enter = x + rim_px + 1;
      outside -= (leave < 0 || !a[leave]) ? 1 : 0;
      outside += (enter >= w || !a[enter]) ? 1 : 0;
    }
  }
  for (int x = 0; x < w; ++x) {
    int outside = 0;
    for (int y = -rim_px; y <= rim_px; ++y) outside += (y < 0 || y >= h || !rows.at<uint8_t>(y, x)) ? 1 : 0;
    for (int y = 0; y < h; ++y) {
      const int u = x0 + x, v = y0 + y;
      if (outside == 0 && u % stride == 0 && v % stride == 0) {
        ++c.grid;
        c.valid += depth_m(depth, u, v, lo, hi) > 0.0f ? 1 : 0;
      }
      const int leave = y - rim_px, enter = y + rim_px + 1;
      outside -= (leave < 0 || !rows.at<uint8_t>(leave, x)) ? 1 : 0;
      outside += (enter >= h || !rows.at<uint8_t>(enter, x)) ? 1 : 0;
    }
  }
  return c;
}

/// The contour's bounding box (empty contour: an empty box at the origin).
cv::Rect2f bounds(const common::Contour& c) {
  if (c.empty()) return {};
  float x0 = c[0].x, y0 = c[0].y, x1 = x0, y1 = y0;
  for (const auto& q : c) {
    x0 = std::min(x0, q.x);
    y0 = std::min(y0, q.y);
    x1 = std::max(x1, q.x);
    y1 = std::max(y1, q.y);
  }
  return {x0, y0, x1 - x0, y1 - y0};
}

}  // namespace

void validate(const ScreeningParams& p) {
  in_range(p.lidar_min_z_m, 0.0, 10.0, "lidar_min_z_m");
  in_range(p.depth_min_m, 0.0, 100.0, "depth_min_m");
  in_range(p.depth_max_m, 0.0, 1000.0, "depth_max_m");
  if (!(p.depth_max_m > p.depth_min_m)) throw bad_param("depth_max_m: must be > depth_min_m");
  in_range(p.depth_stride_px, 1, 64, "depth_stride_px");
  in_range(p.lidar_occlusion_gate_m, 0.0, 10.0, "lidar_occlusion_gate_m");
  in_range(p.min_depth_coverage, 0.0, 1.0, "min_depth_coverage");
  in_range(p.depth_rim_px, 0, 64, "depth_rim_px");
  try {
    main_cluster_rule(p.main_cluster);
  } catch (const std::invalid_argument& e) {
    throw bad_param(std::string("main_cluster: ") + e.what());
  }
  in_range(p.lidar_cluster_tolerance_m, 1e-9, 10.0, "lidar_cluster_tolerance_m");
  in_range(p.depth_cluster_tolerance_m, 1e-9, 10.0, "depth_cluster_tolerance_m");
  in_range(p.depth_cluster_tolerance_per_m2, 0.0, 1.0, "depth_cluster_tolerance_per_m2");
  in_range(p.depth_cluster_tolerance_max_m, 1e-9, 10.0, "depth_cluster_tolerance_max_m");
  in_range(p.lidar_min_points, 1, 100000, "lidar_min_points");
  in_range(p.depth_min_points, 1, 10000000, "depth_min_points");
  in_range(p.lidar_depth_gate_m, 0.0, 10.0, "lidar_depth_gate_m");
}

DepthRays::DepthRays(const CameraModel& camera) : camera_(camera), width_(static_cast<std::size_t>(camera.width)) {
  rays_.resize(width_ * static_cast<std::size_t>(camera.height));
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      rays_[static_cast<std::size_t>(v) * width_ + static_cast<std::size_t>(u)] = undistort(camera, {u, v}).cast<float>();
    }
  }
}

ScreeningResult screen(const ImagePoints& lidar, const cv::Mat& depth, const DepthRays& rays,
                       const common::InstanceSet& instances, const ScreeningParams& p) {
  validate(p);
  const CameraModel& cam = rays.camera();
  if (!depth.empty() && (depth.cols != cam.width || depth.rows != cam.height ||
                         (depth.type() != CV_16UC1 && depth.type() != CV_32FC1))) {
    throw ProjectionError(ProjectionErrorCode::kDepthMismatch,
                          "depth image " + std::to_string(depth.cols) + "x" + std::to_string(depth.rows) + " type " +
                              std::to_string(depth.type()) + ", camera " + std::to_string(cam.width) + "x" +
                              std::to_string(cam.height) + " (CV_16UC1 mm or CV_32FC1 m)");
  }
  if (instances.image_width != cam.width || instances.image_height != cam.height) {
    throw ProjectionError(ProjectionErrorCode::kInstanceMismatch,
                          "instances of a " + std::to_string(instances.image_width) + "x" +
                              std::to_string(instances.image_height) + " image, camera " + std::to_string(cam.width) +
                              "x" + std::to_string(cam.height));
  }
  const MainClusterRule rule = main_cluster_rule(p.main_cluster);
  const auto lo = static_cast<float>(p.depth_min_m), hi = static_cast<float>(p.depth_max_m);
  const int stride = p.depth_stride_px;
  const auto gate = static_cast<float>(p.lidar_occlusion_gate_m);

  ScreeningResult result;
  if (!depth.empty()) {
    for (int v = 0; v < cam.height; v += stride) {
      for (int u = 0; u < cam.width; u += stride) result.depth_valid_pixels += depth_m(depth, u, v, lo, hi) > 0.0f ? 1 : 0;
    }
  }
  const bool occlusion_check = gate > 0.0f && result.depth_valid_pixels > 0;
  // The depth-coverage rule needs a depth image with valid pixels too (all zero: a failed camera, not near objects).
  const bool coverage_check = p.min_depth_coverage > 0.0 && result.depth_valid_pixels > 0;
  // The depth gate needs valid depth in the frame too (without it the LiDAR measures alone).
  const bool depth_gate = p.lidar_depth_gate_m > 0.0 && result.depth_valid_pixels > 0;
  const auto depth_gate_m = static_cast<float>(p.lidar_depth_gate_m);
  // Marks the depth pixels already taken for the current instance (several contours may overlap).
  std::vector<uint32_t> mark(depth.empty() ? 0 : static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height), 0);

  result.objects.reserve(instances.instances.size());
  for (std::size_t n = 0; n < instances.instances.size(); ++n) {
    const common::Instance& in = instances.instances[n];
    ObjectScreening o;
    o.instance_id = in.id;
    o.object_class = in.object_class;
    if (in.contours.empty()) ++result.instances_without_contour;

    // Depth: pixels of the stride grid in any contour.
    if (!depth.empty()) {
      const auto stamp = static_cast<uint32_t>(n + 1);
      std::vector<PixelSpan> spans;
      for (const auto& c : in.contours) {
        const std::vector<PixelSpan> cs = polygon_spans(c, cam.width, cam.height);
        if (coverage_check) spans.insert(spans.end(), cs.begin(), cs.end());
        for (const PixelSpan& s : cs) {
          if (s.y % stride != 0) continue;
          const int x0 = ((s.x_begin + stride - 1) / stride) * stride;
          for (int u = x0; u <= s.x_end; u += stride) {
            const std::size_t k = static_cast<std::size_t>(s.y) * static_cast<std::size_t>(cam.width) + static_cast<std::size_t>(u);
            if (mark[k] == stamp) continue;
            mark[k] = stamp;
            const float z = depth_m(depth, u, s.y, lo, hi);
            if (z <= 0.0f) continue;
            const Eigen::Vector2f r = rays.ray(u, s.y);
            o.depth_points_m.emplace_back(z * r.x(), z * r.y(), z);
          }
        }
      }
      // Depth coverage of the interior (the rim a boundary error lets in left out): an object the depth camera did
      // not measure has its valid pixels only there, and they, and the LiDAR points agreeing with them, are not it.
      if (coverage_check) {
        const InteriorCoverage ic = interior_coverage(spans, depth, stride, p.depth_rim_px, lo, hi);
        o.depth_interior_pixels = ic.grid;
        o.depth_interior_valid = ic.valid;
        o.depth_unmeasured = ic.grid >= static_cast<std::size_t>(p.depth_min_points) &&
                             static_cast<double>(ic.valid) < p.min_depth_coverage * static_cast<double>(ic.grid);
      }
    }
    o.depth_inside = o.depth_points_m.size();
    if (o.depth_unmeasured) o.depth_points_m.clear();

    // A merged leaf's label mask (leaf_merge.hpp): fragments 1..254, filled gaps 255.
    const bool gap_labels = p.lidar_drop_on_gap_fill && !in.fragment_ids.empty() && !in.mask.empty() &&
                            in.mask.type() == CV_8UC1 && in.mask.rows == in.box.height && in.mask.cols == in.box.width;
    const auto on_gap_fill = [&in](const Eigen::Vector2f& px) {
      const int u = static_cast<int>(std::lround(px.x())) - in.box.x, v = static_cast<int>(std::lround(px.y())) - in.box.y;
      return u >= 0 && v >= 0 && u < in.mask.cols && v < in.mask.rows && in.mask.at<uint8_t>(v, u) == kGapFillLabel;
    };

    // LiDAR: points whose pixel is in any contour (bounding-box prefilter per contour).
    std::vector<cv::Rect2f> boxes;
    for (const auto& c : in.contours) boxes.push_back(bounds(c));
    for (std::size_t i = 0; i < lidar.pixels_px.size(); ++i) {
      const Eigen::Vector2f& px = lidar.pixels_px[i];
      for (std::size_t c = 0; c < in.contours.size(); ++c) {
        const cv::Rect2f& b = boxes[c];
        if (px.x() < b.x - 1e-3f || px.y() < b.y - 1e-3f || px.x() > b.x + b.width + 1e-3f || px.y() > b.y + b.height + 1e-3f) continue;
        if (inside_polygon(in.contours[c], px.x(), px.y())) {
          ++o.lidar_inside;
          if (gap_labels && on_gap_fill(px)) {
            ++o.lidar_on_gap_fill;
            break;
          }
          if (occlusion_check && o.depth_unmeasured) {
            ++o.lidar_on_depth_hole;
            if (!p.lidar_keep_on_depth_hole) {
              ++o.lidar_dropped_on_hole;
              break;
            }
          } else if (occlusion_check) {
            const int u = std::clamp(static_cast<int>(std::lround(px.x())), 0, cam.width - 1);
            const int v = std::clamp(static_cast<int>(std::lround(px.y())), 0, cam.height - 1);
            const float zd = depth_m(depth, u, v, lo, hi);
            if (zd <= 0.0f) {
              ++o.lidar_on_depth_hole;
              if (!p.lidar_keep_on_depth_hole) {
                ++o.lidar_dropped_on_hole;
                break;
              }
            } else if (std::abs(lidar.points_camera_m[i].z() - zd) > gate) {
              ++o.lidar_occluded;
              break;
            }
          }
          o.lidar_points_m.push_back(lidar.points_camera_m[i]);
          o.lidar_source_index.push_back(lidar.source_index[i]);
          break;
        }
      }
    }

    if (p.cluster) {
      o.depth_cluster_tolerance_m = depth_tolerance(o.depth_points_m, p);
      o.depth_clusters = keep_main_cluster(o.depth_points_m, nullptr, o.depth_cluster_tolerance_m,
                                           static_cast<std::size_t>(p.depth_min_points), rule);
    }
    // Depth gate: the LiDAR points within the Z_C range of the object's kept depth points, widened by the gate (before
    // the LiDAR's own clustering, so that strays cannot become the main cluster and drop the object's own points).
    if (depth_gate && !o.depth_unmeasured && !o.lidar_points_m.empty()) {
      if (o.depth_points_m.empty()) {
        if (!p.lidar_keep_without_depth_cluster) {
          o.lidar_without_depth = o.lidar_points_m.size();
          o.lidar_points_m.clear();
          o.lidar_source_index.clear();
        }
      } else {
        float z_lo = o.depth_points_m.front().z(), z_hi = z_lo;
        for (const Eigen::Vector3f& q : o.depth_points_m) {
          z_lo = std::min(z_lo, q.z());
          z_hi = std::max(z_hi, q.z());
        }
        z_lo -= depth_gate_m;
        z_hi += depth_gate_m;
        std::size_t kept = 0;
        for (std::size_t i = 0; i < o.lidar_points_m.size(); ++i) {
          const float z = o.lidar_points_m[i].z();
          if (z < z_lo || z > z_hi) continue;
          o.lidar_points_m[kept] = o.lidar_points_m[i];
          o.lidar_source_index[kept] = o.lidar_source_index[i];
          ++kept;
        }
        o.lidar_off_depth = o.lidar_points_m.size() - kept;
        o.lidar_points_m.resize(kept);
        o.lidar_source_index.resize(kept);
      }
    }
    if (p.cluster) {
      o.lidar_clusters = keep_main_cluster(o.lidar_points_m, &o.lidar_source_index, p.lidar_cluster_tolerance_m,
                                           static_cast<std::size_t>(p.lidar_min_points), rule);
    }
    result.objects.push_back(std::move(o));
  }
  return result;
}

}  // namespace cornfusion::projection
