// Contour screening (paper 2.3, DESIGN §5 step 7): per leaf / stalk instance, the LiDAR points whose
// projection falls in one of its contours and the depth pixels in them (back-projected with the intrinsics),
// each set then reduced to its main Euclidean cluster (euclidean_cluster.hpp) to drop what shows through
// the contour: soil or plants behind, flying pixels at edges.
//
// Depth pixel (u, v) with depth z [m] (16UC1 millimetres or 32FC1 metres; 0 or outside
// [depth_min_m, depth_max_m] = no measurement) -> p_C = z (x_n, y_n, 1), (x_n, y_n) = undistort(u, v).
// Depth pixels are taken every depth_stride_px in u and v (on the pixel grid, not per contour).
// Occlusion check (ours, not the paper's): a LiDAR point in a contour is kept only if the depth image agrees
// at its pixel (|Z_C - z| <= lidar_occlusion_gate_m) or has no value there (lidar_keep_on_depth_hole). The check
// needs a depth image with valid pixels: without one (missing, all zero) every LiDAR point in a contour stays.
// Depth coverage (ours): an object whose contour interior (its pixels more than depth_rim_px from its outline, on
// the stride grid) holds a valid depth on less than min_depth_coverage of its pixels is one the depth camera did
// not measure (nearer than its near limit, black, edge-on). Its valid pixels are then the rim a boundary error of
// the segmentation lets in (soil, plants behind), and so are the LiDAR points that agree with them: it gets no
// depth points, and its LiDAR points count as on depth holes. An interior of fewer than depth_min_points grid
// pixels (a thin or small object) is not judged.
// Depth gate (ours): the per-pixel occlusion check cannot tell a LiDAR point on the object from one on the background
// where the contour is wider than the object (a merge's closing fills the gap between fragments, the segmenter's
// boundary error adds a rim): there both sensors see the background and agree. So a LiDAR point is kept only if its
// Z_C lies within the Z_C range of the object's own kept depth points (its main depth cluster; all its depth points
// without clustering) widened by lidar_depth_gate_m on both sides. A range, not a distance to the nearest depth point:
// at the field's ranges a 2 cm depth clustering (before the range-dependent distance below) splits a leaf's depth (D435 noise 0.005 z^2 = 2-3 cm at 2-2.5 m,
// half of it correlated over 32 px) into many clusters and keeps one part of it, and a nearest-point gate drops the
// LiDAR's points on the other parts (test_projection_sim, wide contours: 24 % of the own points farther than 5 cm
// from the kept cluster; 4.2 % outside its range + 5 cm). The range already holds the depth noise (the cluster's
// points scatter over it); the gate adds the LiDAR's accuracy (2 sigma 2 cm from 0.5 m, 5 cm below) and the object's
// depth outside the kept part. The traced field strays lay 20-25 cm (median) behind their leaves.
// An object with measured depth but no kept depth cluster (fewer than depth_min_points) gets no LiDAR points
// (lidar_keep_without_depth_cluster false): nothing ties them to it, and this is where the strays became the whole
// object. Not gated: objects the depth camera did not measure (depth_unmeasured: lidar_keep_on_depth_hole decides)
// and frames without valid depth (the LiDAR measures alone).
// Gap fill (ours, lidar_drop_on_gap_fill): a merged leaf's mask labels its fragments' pixels 1..254 and the
// outline's filled gaps 255 (leaf_merge.hpp); with the option, LiDAR points on gap pixels are dropped (the inside
// test on the fragments' own outlines).
// Depth clustering distance (ours): max(depth_cluster_tolerance_m, min(depth_cluster_tolerance_per_m2 z^2,
// depth_cluster_tolerance_max_m)), z the median
// Z_C of the object's depth points in its contour — neighbouring depth points differ by the depth noise, which grows
// with z^2; a fixed 2 cm split far leaves into many clusters and kept one part of each (its mean then off the leaf's).
// Then the LiDAR main cluster must have lidar_min_points (2). At the field's ranges (1.5-2.5 m) the rings (2 deg apart)
// lie 5-9 cm apart, more than lidar_cluster_tolerance_m: a cluster is one ring's run across the object, its points
// 0.2 deg (0.5-0.9 cm) apart, so a pair is a 1 cm strip of leaf, a lone point no surface. With the depth gate the
// strays are gone already; on field_row sites 1-2 a minimum of 3 ranged 13 % fewer objects with the LiDAR at the
// same error (docs/algorithms/sync_projection.md).
// A point in the contours of several instances belongs to each of them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "cornfusion/common/instances.hpp"
#include "cornfusion/projection/camera_model.hpp"
#include "cornfusion/projection/euclidean_cluster.hpp"
#include "cornfusion/projection/projection.hpp"

namespace cornfusion::projection {

struct ScreeningParams {
  double lidar_min_z_m = 0.05;             ///< LiDAR points with Z_C <= this are behind the camera [m]
  double depth_min_m = 0.2;                ///< depth pixels nearer than this are no measurement [m]
  double depth_max_m = 10.0;               ///< farther than this neither [m]
  int depth_stride_px = 2;                 ///< every n-th depth pixel in u and v
  /// Occlusion check of LiDAR points against the depth image (0 = off): a LiDAR point whose Z_C differs from
  /// the depth under it by more than this is something the camera does not see there (the two sensors look
  /// from 13 cm apart: parallax) and is dropped [m]. 0.08 m: 3.5 sigma of D435 (0.005 z^2) + LiDAR (1 cm) at 2 m.
  double lidar_occlusion_gate_m = 0.08;
  /// With the check: keep LiDAR points where the depth has no value. Off: on the simulator's field, the points on
  /// depth holes (object edges, nearer than the D435's 0.3 m) are mostly something else (test_projection_sim).
  bool lidar_keep_on_depth_hole = false;
  /// An object with valid depth on less than this share of its contour interior was not measured by the depth
  /// camera (0 = off): no depth points, and with the occlusion check its LiDAR points count as on depth holes. A
  /// measured surface has 1 - dropout (>= 0.95 within 3 m) of its pixels valid; a leaf wholly nearer than the near
  /// limit ~0 (lab_ranging_points point 1: Z_C 0.21-0.24 m, below the D435's 0.3 m; its rim alone has valid depth).
  /// 0.25 (was 0.05): on field_row a leaf 0.25 m away whose interior showed the background on 5-25 % of it was ranged
  /// 40-70 cm too far in every series; 0.25 drops exactly those 3 object-frames, 0.5 also 16 good ones.
  double min_depth_coverage = 0.25;
  /// The rim left out of the interior: the segmentation's boundary error (the oracle's 1 px sigma; 2 = 2 sigma) [px].
  int depth_rim_px = 2;
  bool cluster = true;                     ///< false: keep every point inside the contour
  std::string main_cluster = "largest";    ///< largest | nearest (euclidean_cluster.hpp)
  double lidar_cluster_tolerance_m = 0.05; ///< eq. 3 threshold r for LiDAR points [m] (rings 3.5 cm apart at 1 m)
  double depth_cluster_tolerance_m = 0.02; ///< eq. 3 threshold r for depth points [m] (the smallest, see next)
  /// Range-dependent depth threshold (0 = off): r = max(depth_cluster_tolerance_m, min(c z^2, max)), z the median Z_C of the
  /// object's depth points in its contour [1/m]. Neighbouring depth points differ by the depth noise (D435
  /// 0.005 z^2: 2 cm at 2 m), so a fixed 2 cm breaks a far leaf into many clusters; c = 0.0125 is 2.5 sigma.
  double depth_cluster_tolerance_per_m2 = 0.0125;
  /// ... and at most this [m]: what lies closer behind a far leaf (its own plant's stalk, the soil it touches) must
  /// stay apart.
  double depth_cluster_tolerance_max_m = 0.05;
  int lidar_min_points = 2;                ///< a main LiDAR cluster smaller than this: no LiDAR points
  int depth_min_points = 10;               ///< a main depth cluster smaller than this: no depth points
  /// Depth gate (0 = off): a LiDAR point whose Z_C lies farther than this outside the Z_C range of the object's kept
  /// depth points is not on the surface the depth camera measured as the object and is dropped [m].
  double lidar_depth_gate_m = 0.05;
  /// With the depth gate: an object with measured depth but without a kept depth cluster keeps its LiDAR points.
  bool lidar_keep_without_depth_cluster = false;
  /// Drop LiDAR points on the gap-fill pixels (label 255) of a merged leaf's label mask.
  bool lidar_drop_on_gap_fill = false;

  template <typename B>
  static void describe(B& p) {
    p.field("lidar_min_z_m", &ScreeningParams::lidar_min_z_m, "LiDAR points nearer the camera plane are behind it [m]").range(0.0, 10.0);
    p.field("depth_min_m", &ScreeningParams::depth_min_m, "nearest valid depth [m]").range(0.0, 100.0);
    p.field("depth_max_m", &ScreeningParams::depth_max_m, "farthest valid depth [m]").greater_than(0.0).max(1000.0);
    p.field("depth_stride_px", &ScreeningParams::depth_stride_px, "use every n-th depth pixel in u and v").range(1, 64);
    p.field("lidar_occlusion_gate_m", &ScreeningParams::lidar_occlusion_gate_m,
            "drop LiDAR points farther than this from the depth under them (0 = no check) [m]").range(0.0, 10.0);
    p.field("lidar_keep_on_depth_hole", &ScreeningParams::lidar_keep_on_depth_hole,
            "with the occlusion check: keep LiDAR points where the depth image has no value");
    p.field("min_depth_coverage", &ScreeningParams::min_depth_coverage,
            "objects with valid depth on a smaller share of their contour interior were not measured by the depth "
            "camera: no depth points, LiDAR points count as on depth holes (0 = off)").range(0.0, 1.0);
    p.field("depth_rim_px", &ScreeningParams::depth_rim_px,
            "the contour interior for min_depth_coverage: pixels farther than this from the outline [px]").range(0, 64);
    p.field("cluster", &ScreeningParams::cluster, "reduce each object's points to their main Euclidean cluster");
    p.field("main_cluster", &ScreeningParams::main_cluster, "which cluster is the object's").choices({"largest", "nearest"});
    p.field("lidar_cluster_tolerance_m", &ScreeningParams::lidar_cluster_tolerance_m,
            "Euclidean clustering distance of LiDAR points [m]").greater_than(0.0).max(10.0);
    p.field("depth_cluster_tolerance_m", &ScreeningParams::depth_cluster_tolerance_m,
            "Euclidean clustering distance of depth points (the smallest) [m]").greater_than(0.0).max(10.0);
    p.field("depth_cluster_tolerance_per_m2", &ScreeningParams::depth_cluster_tolerance_per_m2,
            "depth clustering distance grows as this x z^2 with the object's median depth z, as the depth noise "
            "(0 = fixed) [1/m]").range(0.0, 1.0);
    p.field("depth_cluster_tolerance_max_m", &ScreeningParams::depth_cluster_tolerance_max_m,
            "the range-dependent depth clustering distance at most [m]").greater_than(0.0).max(10.0);
    p.field("lidar_min_points", &ScreeningParams::lidar_min_points, "smallest main LiDAR cluster kept").range(1, 100000);
    p.field("depth_min_points", &ScreeningParams::depth_min_points, "smallest main depth cluster kept").range(1, 10000000);
    p.field("lidar_depth_gate_m", &ScreeningParams::lidar_depth_gate_m,
            "drop LiDAR points whose Z_C lies farther than this outside the Z_C range of the object's kept depth "
            "points (0 = off) [m]")
        .range(0.0, 10.0);
    p.field("lidar_keep_without_depth_cluster", &ScreeningParams::lidar_keep_without_depth_cluster,
            "with the depth gate: an object with measured depth but no kept depth cluster keeps its LiDAR points");
    p.field("lidar_drop_on_gap_fill", &ScreeningParams::lidar_drop_on_gap_fill,
            "drop LiDAR points on the filled gaps (label 255) of a merged leaf's label mask");
    p.check("depth_max_m", [](const ScreeningParams& v) -> std::string {
      return v.depth_max_m > v.depth_min_m ? "" : "must be > depth_min_m";
    });
  }
};

/// @throws ProjectionError kBadParameter naming the first field outside the ranges describe() declares.
void validate(const ScreeningParams& params);

/// Per-pixel normalised rays of a camera, computed once (undistortion is iterative).
class DepthRays {
 public:
  explicit DepthRays(const CameraModel& camera);
  const CameraModel& camera() const noexcept { return camera_; }
  /// The normalised (x_n, y_n) of pixel (u, v). @pre 0 <= u < width, 0 <= v < height.
  Eigen::Vector2f ray(int u, int v) const { return rays_[static_cast<std::size_t>(v) * width_ + static_cast<std::size_t>(u)]; }

 private:
  CameraModel camera_;
  std::size_t width_ = 0;
  std::vector<Eigen::Vector2f> rays_;
};

/// What screening found for one instance. Points in the camera optical frame [m].
struct ObjectScreening {
  uint32_t instance_id = 0;
  common::ObjectClass object_class = common::ObjectClass::kUnknown;
  std::vector<Eigen::Vector3f> lidar_points_m;  ///< the kept (main-cluster) LiDAR points
  std::vector<Eigen::Vector3f> depth_points_m;  ///< the kept depth points
  std::vector<uint32_t> lidar_source_index;     ///< index of each kept LiDAR point in the input cloud
  std::size_t lidar_inside = 0;                 ///< LiDAR points in the contours, before the checks
  std::size_t lidar_occluded = 0;               ///< dropped by the occlusion check (depth disagrees)
  std::size_t lidar_on_depth_hole = 0;          ///< in the contours where the depth has no value
  std::size_t lidar_dropped_on_hole = 0;        ///< of lidar_on_depth_hole, dropped (the rules above)
  std::size_t lidar_on_gap_fill = 0;            ///< dropped on a merged leaf's gap fill (lidar_drop_on_gap_fill)
  std::size_t lidar_off_depth = 0;              ///< dropped by the depth gate (outside the depth's Z_C range)
  std::size_t lidar_without_depth = 0;          ///< dropped by the depth gate (the object has no kept depth cluster)
  std::size_t depth_inside = 0;                 ///< valid depth points in the contours, before clustering
  std::size_t depth_interior_pixels = 0;        ///< stride-grid pixels of the contour interior (0: not judged)
  std::size_t depth_interior_valid = 0;         ///< those with a depth measurement
  /// depth_interior_valid < min_depth_coverage * depth_interior_pixels (an interior of >= depth_min_points): the
  /// depth camera did not measure the object; its depth points are dropped and its LiDAR points counted in
  /// lidar_on_depth_hole.
  bool depth_unmeasured = false;
  std::size_t lidar_clusters = 0;               ///< clusters found (0 without clustering)
  std::size_t depth_clusters = 0;
  double depth_cluster_tolerance_m = 0.0;       ///< the depth clustering distance used (0 without clustering)
};

struct ScreeningResult {
  std::vector<ObjectScreening> objects;       ///< one per instance, in input order
  std::size_t instances_without_contour = 0;  ///< instances with no contour (their objects are empty)
  std::size_t depth_valid_pixels = 0;         ///< valid depth pixels on the stride grid, whole image
};

/// Screens the instances of one synchronised frame.
/// @param lidar   project_points() of the scan into `rays.camera()` (may be empty: no LiDAR points)
/// @param depth   CV_16UC1 [mm] or CV_32FC1 [m] of the camera's size, or empty (no depth points)
/// @throws ProjectionError kDepthMismatch (size or type), kInstanceMismatch (instances of another image size),
///         kBadParameter (validate(params)).
ScreeningResult screen(const ImagePoints& lidar, const cv::Mat& depth, const DepthRays& rays,
                       const common::InstanceSet& instances, const ScreeningParams& params);

}  // namespace cornfusion::projection
