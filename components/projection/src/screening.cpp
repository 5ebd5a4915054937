#include "cornfusion/projection/screening.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/core.hpp>

#include "cornfusion/projection/errors.hpp"
#include "cornfusion/projection/polygon.hpp"

namespace cornfusion::projection {
namespace {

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
  try {
    main_cluster_rule(p.main_cluster);
  } catch (const std::invalid_argument& e) {
    throw bad_param(std::string("main_cluster: ") + e.what());
  }
  in_range(p.lidar_cluster_tolerance_m, 1e-9, 10.0, "lidar_cluster_tolerance_m");
  in_range(p.depth_cluster_tolerance_m, 1e-9, 10.0, "depth_cluster_tolerance_m");
  in_range(p.lidar_min_points, 1, 100000, "lidar_min_points");
  in_range(p.depth_min_points, 1, 10000000, "depth_min_points");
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
  // Marks the depth pixels already taken for the current instance (several contours may overlap).
  std::vector<uint32_t> mark(depth.empty() ? 0 : static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height), 0);

  result.objects.reserve(instances.instances.size());
  for (std::size_t n = 0; n < instances.instances.size(); ++n) {
    const common::Instance& in = instances.instances[n];
    ObjectScreening o;
    o.instance_id = in.id;
    o.object_class = in.object_class;
    if (in.contours.empty()) ++result.instances_without_contour;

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
          if (occlusion_check) {
            const int u = std::clamp(static_cast<int>(std::lround(px.x())), 0, cam.width - 1);
            const int v = std::clamp(static_cast<int>(std::lround(px.y())), 0, cam.height - 1);
            const float zd = depth_m(depth, u, v, lo, hi);
            if (zd <= 0.0f) {
              ++o.lidar_on_depth_hole;
              if (!p.lidar_keep_on_depth_hole) break;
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

    // Depth: pixels of the stride grid in any contour.
    if (!depth.empty()) {
      const auto stamp = static_cast<uint32_t>(n + 1);
      for (const auto& c : in.contours) {
        for (const PixelSpan& s : polygon_spans(c, cam.width, cam.height)) {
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
    }
    o.depth_inside = o.depth_points_m.size();

    if (p.cluster) {
      o.lidar_clusters = keep_main_cluster(o.lidar_points_m, &o.lidar_source_index, p.lidar_cluster_tolerance_m,
                                           static_cast<std::size_t>(p.lidar_min_points), rule);
      o.depth_clusters = keep_main_cluster(o.depth_points_m, nullptr, p.depth_cluster_tolerance_m,
                                           static_cast<std::size_t>(p.depth_min_points), rule);
    }
    result.objects.push_back(std::move(o));
  }
  return result;
}

}  // namespace cornfusion::projection
