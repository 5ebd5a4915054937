// Projection (eqs. 1-2) and FOV matching, the camera models against OpenCV's projectPoints (an independent
// implementation of the same models), point in polygon, kd-tree, Euclidean clustering rules, screening,
// the transform tree. components/projection.
#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

#include "cornfusion/projection/camera_model.hpp"
#include "cornfusion/projection/errors.hpp"
#include "cornfusion/projection/euclidean_cluster.hpp"
#include "cornfusion/projection/kdtree.hpp"
#include "cornfusion/projection/polygon.hpp"
#include "cornfusion/projection/projection.hpp"
#include "cornfusion/projection/screening.hpp"
#include "cornfusion/projection/transform_tree.hpp"

namespace {

namespace cp = cornfusion::projection;
namespace cc = cornfusion::common;
using cp::ProjectionErrorCode;

cc::CameraIntrinsics intrinsics(const std::string& model = "", std::vector<double> d = {}) {
  cc::CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx_px = 500.0;
  k.fy_px = 400.0;
  k.cx_px = 320.0;
  k.cy_px = 240.0;
  k.distortion_model = model;
  k.distortion = std::move(d);
  return k;
}

/// LiDAR (x forward, y left, z up) -> camera optical (z forward, x right, y down), camera 0.1 m below the LiDAR.
Eigen::Isometry3d T_camera_lidar() {
  Eigen::Matrix3d R;
  R << 0, -1, 0,  //
      0, 0, -1,   //
      1, 0, 0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(0.0, -0.1, 0.0);  // p_C = R p_L + t: the LiDAR origin is 0.1 m above (y down)
  return T;
}

template <typename F>
ProjectionErrorCode code_of(F&& f) {
  try {
    f();
  } catch (const cp::ProjectionError& e) {
    return e.code();
  }
  ADD_FAILURE() << "no ProjectionError";
  return ProjectionErrorCode::kBadParameter;
}

// ---- projection (eqs. 1-2) ------------------------------------------------------------------------

TEST(Projection, MatchesAHandComputedPinholeCamera) {
  const cp::CameraModel cam = cp::make_camera_model(intrinsics());
  // p_L = (2, 0.5, 0.2) -> p_C = (-0.5, -0.2 - 0.1, 2) = (-0.5, -0.3, 2)
  // u = 500 * (-0.5 / 2) + 320 = 195, v = 400 * (-0.3 / 2) + 240 = 180.
  const auto out = cp::project_points({Eigen::Vector3f(2.0f, 0.5f, 0.2f)}, T_camera_lidar(), cam);
  ASSERT_EQ(out.pixels_px.size(), 1u);
  EXPECT_NEAR(out.pixels_px[0].x(), 195.0f, 1e-4f);
  EXPECT_NEAR(out.pixels_px[0].y(), 180.0f, 1e-4f);
  EXPECT_NEAR(out.points_camera_m[0].x(), -0.5f, 1e-6f);
  EXPECT_NEAR(out.points_camera_m[0].y(), -0.3f, 1e-6f);
  EXPECT_NEAR(out.points_camera_m[0].z(), 2.0f, 1e-6f);
  EXPECT_EQ(out.source_index[0], 0u);
}

TEST(Projection, RemovesPointsBehindOutsideAndNonFiniteFirst) {
  const cp::CameraModel cam = cp::make_camera_model(intrinsics());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Eigen::Vector3f> pts = {
      {-1.0f, 0.0f, 0.0f},   // behind (Z_C = -1)
      {0.0f, 0.0f, 0.0f},    // at the camera plane (Z_C = 0 <= min_depth)
      {1.0f, 5.0f, 0.0f},    // u = 500 * (-5) + 320 < 0: outside
      {nan, 0.0f, 0.0f},     // not finite
      {2.0f, 0.0f, -0.1f},   // centre of the image: kept
  };
  const auto out = cp::project_points(pts, T_camera_lidar(), cam);
  EXPECT_EQ(out.behind_camera, 2u);
  EXPECT_EQ(out.outside_fov, 1u);
  EXPECT_EQ(out.non_finite, 1u);
  ASSERT_EQ(out.source_index.size(), 1u);
  EXPECT_EQ(out.source_index[0], 4u);
  EXPECT_NEAR(out.pixels_px[0].x(), 320.0f, 1e-4f);
  EXPECT_NEAR(out.pixels_px[0].y(), 240.0f, 1e-4f);
}

TEST(Projection, ImageBoundsFollowThePixelCentreConvention) {
  const cp::CameraModel cam = cp::make_camera_model(intrinsics());
  EXPECT_TRUE(cp::in_image(cam, -0.5, -0.5));
  EXPECT_FALSE(cp::in_image(cam, -0.5001, 0.0));
  EXPECT_TRUE(cp::in_image(cam, 639.49, 479.49));
  EXPECT_FALSE(cp::in_image(cam, 639.5, 0.0));
  EXPECT_FALSE(cp::in_image(cam, 0.0, 479.5));
}

TEST(Projection, EmptyCloudGivesEmptyOutput) {
  const auto out = cp::project_points({}, T_camera_lidar(), cp::make_camera_model(intrinsics()));
  EXPECT_TRUE(out.pixels_px.empty());
  EXPECT_EQ(out.behind_camera + out.outside_fov + out.non_finite, 0u);
}

TEST(Projection, BadExtrinsicsThrow) {
  const cp::CameraModel cam = cp::make_camera_model(intrinsics());
  Eigen::Isometry3d scaled = T_camera_lidar();
  scaled.linear() *= 2.0;
  EXPECT_EQ(code_of([&] { cp::project_points({}, scaled, cam); }), ProjectionErrorCode::kBadExtrinsics);
  Eigen::Isometry3d nan = T_camera_lidar();
  nan.translation().x() = std::nan("");
  EXPECT_EQ(code_of([&] { cp::project_points({}, nan, cam); }), ProjectionErrorCode::kBadExtrinsics);
  Eigen::Isometry3d mirror = Eigen::Isometry3d::Identity();
  mirror.linear()(0, 0) = -1.0;
  EXPECT_EQ(code_of([&] { cp::validate_extrinsics(mirror); }), ProjectionErrorCode::kBadExtrinsics);
}

TEST(CameraModel, BadIntrinsicsThrow) {
  auto k = intrinsics();
  k.fx_px = 0.0;
  EXPECT_EQ(code_of([&] { cp::make_camera_model(k); }), ProjectionErrorCode::kBadIntrinsics);
  k = intrinsics();
  k.fy_px = std::nan("");
  EXPECT_EQ(code_of([&] { cp::make_camera_model(k); }), ProjectionErrorCode::kBadIntrinsics);
  k = intrinsics();
  k.width = 0;
  EXPECT_EQ(code_of([&] { cp::make_camera_model(k); }), ProjectionErrorCode::kBadIntrinsics);
  EXPECT_EQ(code_of([&] { cp::make_camera_model(intrinsics("kannala", {0, 0, 0, 0})); }), ProjectionErrorCode::kBadIntrinsics);
  EXPECT_EQ(code_of([&] { cp::make_camera_model(intrinsics("plumb_bob", {0.1, 0.0})); }), ProjectionErrorCode::kBadIntrinsics);
  EXPECT_EQ(code_of([&] { cp::make_camera_model(intrinsics("plumb_bob", {0.1, 0, 0, 0, std::nan("")})); }),
            ProjectionErrorCode::kBadIntrinsics);
  EXPECT_EQ(code_of([&] { cp::make_camera_model(intrinsics("", {0.1})); }), ProjectionErrorCode::kBadIntrinsics);
  // So strong a barrel that the image corners are out of the model's reach (max of r - 0.5 r^3 < corner radius).
  EXPECT_EQ(code_of([&] { cp::make_camera_model(intrinsics("plumb_bob", {-0.5, 0, 0, 0, 0})); }),
            ProjectionErrorCode::kBadIntrinsics);
}

TEST(CameraModel, ZeroPlumbBobIsThePinhole) {
  const auto cam = cp::make_camera_model(intrinsics("plumb_bob", {0, 0, 0, 0, 0}));
  EXPECT_EQ(cam.model, cp::DistortionModel::kNone);
  EXPECT_TRUE(std::isinf(cam.fov_radius));
}

/// Points in front of the camera spread over (and a little beyond) its field of view, seeded.
std::vector<cv::Point3d> points_in_view(int n, double spread, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> xy(-spread, spread), z(0.5, 4.0);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < n; ++i) {
    const double zz = z(rng);
    pts.emplace_back(xy(rng) * zz, 0.75 * xy(rng) * zz, zz);
  }
  return pts;
}

struct DistortionCase {
  const char* model;
  std::vector<double> d;
};

class DistortionVsOpenCv : public ::testing::TestWithParam<DistortionCase> {};

TEST_P(DistortionVsOpenCv, ProjectionAgreesWithProjectPoints) {
  const DistortionCase& c = GetParam();
  auto k = intrinsics(c.model, c.d);
  k.skew = 0.0;  // cv::projectPoints has no skew for the pinhole models
  const cp::CameraModel cam = cp::make_camera_model(k);
  const auto pts = points_in_view(2000, 0.6, 7);
  cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  std::vector<cv::Point2d> ref;
  if (std::string(c.model) == "equidistant") {
    cv::fisheye::projectPoints(pts, ref, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cv::Mat(c.d), 0.0);
  } else {
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cv::Mat(c.d), ref);
  }
  double worst = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d xn(pts[i].x / pts[i].z, pts[i].y / pts[i].z);
    const Eigen::Vector2d uv = cp::to_pixel(cam, cp::distort(cam, xn));
    worst = std::max(worst, std::hypot(uv.x() - ref[i].x, uv.y() - ref[i].y));
  }
  EXPECT_LT(worst, 1e-8) << "largest difference from OpenCV [px]";
}

TEST_P(DistortionVsOpenCv, UndistortInvertsDistortOverTheImage) {
  const DistortionCase& c = GetParam();
  const cp::CameraModel cam = cp::make_camera_model(intrinsics(c.model, c.d));
  double worst = 0.0;
  for (double v = -0.5; v <= 479.5; v += 15.9) {
    for (double u = -0.5; u <= 639.5; u += 15.9) {
      const Eigen::Vector2d uv = cp::to_pixel(cam, cp::distort(cam, cp::undistort(cam, {u, v})));
      worst = std::max(worst, (uv - Eigen::Vector2d(u, v)).norm());
    }
  }
  EXPECT_LT(worst, 1e-8);
}

INSTANTIATE_TEST_SUITE_P(Models, DistortionVsOpenCv,
                         ::testing::Values(DistortionCase{"plumb_bob", {-0.12, 0.05, 0.001, -0.0005, 0.01}},
                                           DistortionCase{"rational_polynomial", {-0.3, 0.1, 0.001, -0.002, 0.01, -0.1, 0.05, 0.01}},
                                           DistortionCase{"equidistant", {0.05, -0.01, 0.002, -0.0005}}),
                         [](const auto& param_info) { return std::string(param_info.param.model); });

TEST(Projection, DistortedProjectionMatchesOpenCvEndToEnd) {
  // The whole of eqs. 1-2 with distortion: LiDAR points through T and the camera vs cv::projectPoints with rvec/tvec.
  const std::vector<double> d = {-0.12, 0.05, 0.001, -0.0005, 0.01};
  const cp::CameraModel cam = cp::make_camera_model(intrinsics("plumb_bob", d));
  const Eigen::Isometry3d T = T_camera_lidar();
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> fwd(0.5f, 4.0f), side(-1.5f, 1.5f);
  std::vector<Eigen::Vector3f> lidar;
  std::vector<cv::Point3d> lidar_cv;
  for (int i = 0; i < 3000; ++i) {
    lidar.emplace_back(fwd(rng), side(rng), 0.5f * side(rng));
    lidar_cv.emplace_back(lidar.back().x(), lidar.back().y(), lidar.back().z());
  }
  cv::Mat R, rvec;
  cv::eigen2cv(Eigen::Matrix3d(T.linear()), R);
  cv::Rodrigues(R, rvec);
  const cv::Vec3d tvec(T.translation().x(), T.translation().y(), T.translation().z());
  cv::Mat K = (cv::Mat_<double>(3, 3) << 500, 0, 320, 0, 400, 240, 0, 0, 1);
  std::vector<cv::Point2d> ref;
  cv::projectPoints(lidar_cv, rvec, tvec, K, cv::Mat(d), ref);
  const auto out = cp::project_points(lidar, T, cam);
  ASSERT_GT(out.pixels_px.size(), 500u);
  double worst = 0.0;
  for (std::size_t i = 0; i < out.pixels_px.size(); ++i) {
    const cv::Point2d& r = ref[out.source_index[i]];
    worst = std::max(worst, std::hypot(static_cast<double>(out.pixels_px[i].x()) - r.x, static_cast<double>(out.pixels_px[i].y()) - r.y));
  }
  EXPECT_LT(worst, 1e-3) << "px (float output)";
  // Every point OpenCV puts well inside the image and that is in front is kept, and only those.
  std::size_t expected = 0;
  for (std::size_t i = 0; i < lidar.size(); ++i) {
    const Eigen::Vector3d pc = T * lidar[i].cast<double>();
    if (pc.z() > 0.05 && cp::in_image(cam, ref[i].x, ref[i].y)) ++expected;
  }
  EXPECT_EQ(out.pixels_px.size(), expected);
}

TEST(Projection, FovGuardRejectsPointsTheDistortionFoldsBackIntoTheImage) {
  // Barrel distortion: radial = 1 - 0.15 r^2 turns negative beyond r = 2.58, mirroring far-off points inwards.
  const cp::CameraModel cam = cp::make_camera_model(intrinsics("plumb_bob", {-0.15, 0, 0, 0, 0}));
  const Eigen::Vector2d far_off(2.7, 0.0);  // 70 deg off axis, lands at x_d = -0.25
  const Eigen::Vector2d uv = cp::to_pixel(cam, cp::distort(cam, far_off));
  ASSERT_TRUE(cp::in_image(cam, uv.x(), uv.y())) << "the model folds it into the image";
  EXPECT_GT(far_off.norm(), cam.fov_radius);
  Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  const auto out = cp::project_points({Eigen::Vector3f(2.7f, 0.0f, 1.0f), Eigen::Vector3f(0.1f, 0.0f, 1.0f)}, I, cam);
  EXPECT_EQ(out.outside_fov, 1u);
  ASSERT_EQ(out.source_index.size(), 1u);
  EXPECT_EQ(out.source_index[0], 1u);
}

// ---- point in polygon -------------------------------------------------------------------------------

using Poly = std::vector<cv::Point2f>;

TEST(Polygon, InsideOutsideOfASquare) {
  const Poly sq = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  EXPECT_TRUE(cp::inside_polygon(sq, 5, 5));
  EXPECT_FALSE(cp::inside_polygon(sq, -1, 5));
  EXPECT_FALSE(cp::inside_polygon(sq, 11, 5));
  EXPECT_FALSE(cp::inside_polygon(sq, 5, 10.01));
}

TEST(Polygon, BoundaryVerticesAndEdgesAreInside) {
  const Poly sq = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  for (auto [x, y] : std::vector<std::pair<double, double>>{{0, 0}, {10, 0}, {10, 10}, {0, 10}, {5, 0}, {5, 10}, {0, 5}, {10, 5}}) {
    EXPECT_TRUE(cp::inside_polygon(sq, x, y)) << x << ", " << y;
  }
  const Poly tri = {{0, 0}, {4, 4}, {8, 0}};
  EXPECT_TRUE(cp::inside_polygon(tri, 2, 2));    // on the diagonal edge
  EXPECT_FALSE(cp::inside_polygon(tri, 2, 2.01));
}

TEST(Polygon, RayThroughAVertexCountsOnce) {
  // The ray y = 5 from (1, 5) passes exactly through the vertex (5, 5)... of a diamond: inside.
  const Poly diamond = {{5, 0}, {10, 5}, {5, 10}, {0, 5}};
  EXPECT_TRUE(cp::inside_polygon(diamond, 3, 5));
  EXPECT_FALSE(cp::inside_polygon(diamond, -1, 5));  // passes through vertices (0,5) and (10,5)
  // A spike: the ray y = 5 touches the local maximum vertex (4, 5) from below only.
  const Poly spike = {{0, 0}, {4, 5}, {8, 0}, {8, 8}, {0, 8}};
  EXPECT_FALSE(cp::inside_polygon(spike, 4, 4));
  EXPECT_TRUE(cp::inside_polygon(spike, 4, 6));
  EXPECT_TRUE(cp::inside_polygon(spike, 1, 5));
}

TEST(Polygon, ConcaveNotchIsOutside) {
  const Poly u = {{0, 0}, {9, 0}, {9, 9}, {6, 9}, {6, 3}, {3, 3}, {3, 9}, {0, 9}};
  EXPECT_TRUE(cp::inside_polygon(u, 1, 5));
  EXPECT_TRUE(cp::inside_polygon(u, 7, 5));
  EXPECT_FALSE(cp::inside_polygon(u, 4.5, 6));
  EXPECT_TRUE(cp::inside_polygon(u, 4.5, 3));  // on the notch's bottom edge
}

TEST(Polygon, SelfTouchingAndSelfIntersectingFollowEvenOdd) {
  // Two squares touching at (5, 5), traced as one contour (what findContours gives for a pinched mask).
  const Poly pinched = {{0, 0}, {5, 0}, {5, 5}, {10, 5}, {10, 10}, {5, 10}, {5, 5}, {0, 5}};
  EXPECT_TRUE(cp::inside_polygon(pinched, 2, 2));
  EXPECT_TRUE(cp::inside_polygon(pinched, 7, 7));
  EXPECT_TRUE(cp::inside_polygon(pinched, 5, 5));
  EXPECT_FALSE(cp::inside_polygon(pinched, 7, 2));
  // A bow tie: both lobes inside, the crossing point on the boundary.
  const Poly bow = {{0, 0}, {10, 10}, {10, 0}, {0, 10}};
  EXPECT_TRUE(cp::inside_polygon(bow, 1, 5));
  EXPECT_TRUE(cp::inside_polygon(bow, 9, 5));
  EXPECT_FALSE(cp::inside_polygon(bow, 5, 1));
  EXPECT_TRUE(cp::inside_polygon(bow, 5, 5));
}

TEST(Polygon, DegenerateAndNonFinitePolygons) {
  EXPECT_FALSE(cp::inside_polygon({}, 0, 0));
  const Poly seg = {{0, 0}, {10, 0}};
  EXPECT_TRUE(cp::inside_polygon(seg, 5, 0));    // on it
  EXPECT_FALSE(cp::inside_polygon(seg, 5, 1));
  const Poly collinear = {{0, 0}, {5, 0}, {10, 0}};
  EXPECT_TRUE(cp::inside_polygon(collinear, 7, 0));
  EXPECT_FALSE(cp::inside_polygon(collinear, 7, 0.5));
  const Poly nan = {{0, 0}, {std::nanf(""), 0}, {10, 10}};
  EXPECT_FALSE(cp::inside_polygon(nan, 1, 0.5));
  EXPECT_TRUE(cp::polygon_spans(nan, 20, 20).empty());
  EXPECT_TRUE(cp::polygon_spans({}, 20, 20).empty());
}

/// Checks polygon_spans against inside_polygon on every pixel of a w x h image.
void expect_spans_match(const Poly& poly, int w, int h) {
  std::vector<char> in_spans(static_cast<std::size_t>(w * h), 0);
  for (const auto& s : cp::polygon_spans(poly, w, h)) {
    ASSERT_GE(s.y, 0);
    ASSERT_LT(s.y, h);
    ASSERT_LE(s.x_begin, s.x_end);
    for (int x = s.x_begin; x <= s.x_end; ++x) {
      ASSERT_FALSE(in_spans[static_cast<std::size_t>(s.y * w + x)]) << "overlapping spans";
      in_spans[static_cast<std::size_t>(s.y * w + x)] = 1;
    }
  }
  int mismatches = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (cp::inside_polygon(poly, x, y) != static_cast<bool>(in_spans[static_cast<std::size_t>(y * w + x)])) ++mismatches;
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(Polygon, SpansAreExactlyThePixelsInside) {
  expect_spans_match({{0, 0}, {10, 0}, {10, 10}, {0, 10}}, 20, 20);
  expect_spans_match({{0, 0}, {9, 0}, {9, 9}, {6, 9}, {6, 3}, {3, 3}, {3, 9}, {0, 9}}, 12, 12);
  expect_spans_match({{0, 0}, {5, 0}, {5, 5}, {10, 5}, {10, 10}, {5, 10}, {5, 5}, {0, 5}}, 12, 12);
  expect_spans_match({{5, 0}, {10, 5}, {5, 10}, {0, 5}}, 12, 12);
  expect_spans_match({{0, 0}, {4, 5}, {8, 0}, {8, 8}, {0, 8}}, 10, 10);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> ci(-5, 45);
  std::uniform_real_distribution<float> cf(-5.0f, 45.0f);
  for (int k = 0; k < 40; ++k) {  // random star-ish polygons, integer and fractional vertices, partly outside
    Poly p;
    const int n = 3 + k % 9;
    for (int i = 0; i < n; ++i) p.emplace_back(k % 2 ? cv::Point2f(static_cast<float>(ci(rng)), static_cast<float>(ci(rng))) : cv::Point2f(cf(rng), cf(rng)));
    expect_spans_match(p, 40, 40);
  }
}

TEST(Polygon, HugeContourIsClippedToTheImage) {
  const Poly huge = {{-1e9f, -1e9f}, {1e9f, -1e9f}, {1e9f, 1e9f}, {-1e9f, 1e9f}};
  const auto spans = cp::polygon_spans(huge, 64, 48);
  ASSERT_EQ(spans.size(), 48u);
  for (const auto& s : spans) {
    EXPECT_EQ(s.x_begin, 0);
    EXPECT_EQ(s.x_end, 63);
  }
}

// ---- kd-tree and Euclidean clustering ---------------------------------------------------------------

std::vector<Eigen::Vector3f> random_cloud(int n, float extent, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, extent);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  return pts;
}

TEST(KdTree, RadiusSearchEqualsBruteForce) {
  const auto pts = random_cloud(3000, 1.0f, 5);
  const cp::KdTree3 tree(pts);
  std::vector<uint32_t> found;
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3f& c = pts[static_cast<std::size_t>(q * 13)];
    const float r = 0.02f + 0.001f * static_cast<float>(q);
    tree.radius_search(c, r, found);
    std::sort(found.begin(), found.end());
    std::vector<uint32_t> brute;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if ((pts[i] - c).squaredNorm() < r * r) brute.push_back(static_cast<uint32_t>(i));
    }
    ASSERT_EQ(found, brute) << "query " << q;
  }
  tree.radius_search(pts[0], 0.0f, found);
  EXPECT_TRUE(found.empty());
  const cp::KdTree3 empty({});
  empty.radius_search(Eigen::Vector3f::Zero(), 1.0f, found);
  EXPECT_TRUE(found.empty());
}

TEST(EuclideanClusters, SeparatedBlobsAreSeparateClusters) {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 30; ++i) pts.emplace_back(0.01f * static_cast<float>(i), 0.0f, 1.0f);  // a line 1 cm spaced
  for (int i = 0; i < 10; ++i) pts.emplace_back(1.0f + 0.01f * static_cast<float>(i), 0.0f, 3.0f);
  pts.emplace_back(std::nanf(""), 0.0f, 0.0f);
  cp::ClusterOptions o;
  o.tolerance_m = 0.015;
  const auto c = cp::euclidean_clusters(pts, o);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].size(), 30u);  // largest first
  EXPECT_EQ(c[1].size(), 10u);
  EXPECT_EQ(c[1].front(), 30u);
  o.tolerance_m = 0.009;  // below the spacing: every point alone
  EXPECT_EQ(cp::euclidean_clusters(pts, o).size(), 40u);
  o.tolerance_m = 0.015;
  o.min_points = 11;
  EXPECT_EQ(cp::euclidean_clusters(pts, o).size(), 1u);
  o.min_points = 1;
  o.max_points = 20;
  EXPECT_EQ(cp::euclidean_clusters(pts, o).size(), 1u);
  EXPECT_TRUE(cp::euclidean_clusters({}, cp::ClusterOptions{}).empty());
  o.tolerance_m = 0.0;
  EXPECT_THROW(cp::euclidean_clusters(pts, o), std::invalid_argument);
}

TEST(EuclideanClusters, MainClusterRules) {
  // Cluster A: 5 points at z = 2; cluster B: 5 points at z = 1; cluster C: 8 points at z = 3.
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 5; ++i) pts.emplace_back(0.01f * static_cast<float>(i), 0.0f, 2.0f);
  for (int i = 0; i < 5; ++i) pts.emplace_back(0.01f * static_cast<float>(i), 0.0f, 1.0f);
  cp::ClusterOptions o;
  o.tolerance_m = 0.02;
  auto c = cp::euclidean_clusters(pts, o);
  ASSERT_EQ(c.size(), 2u);
  // Equal sizes: the nearer (z = 1) wins.
  EXPECT_EQ(c[static_cast<std::size_t>(cp::main_cluster(pts, c, cp::MainClusterRule::kLargest))].front(), 5u);
  for (int i = 0; i < 8; ++i) pts.emplace_back(0.01f * static_cast<float>(i), 0.0f, 3.0f);
  c = cp::euclidean_clusters(pts, o);
  EXPECT_EQ(c[static_cast<std::size_t>(cp::main_cluster(pts, c, cp::MainClusterRule::kLargest))].size(), 8u);
  EXPECT_EQ(c[static_cast<std::size_t>(cp::main_cluster(pts, c, cp::MainClusterRule::kNearest))].front(), 5u);
  EXPECT_EQ(cp::main_cluster(pts, {}, cp::MainClusterRule::kLargest), -1);
  EXPECT_THROW(cp::main_cluster_rule("biggest"), std::invalid_argument);
}

// ---- screening --------------------------------------------------------------------------------------

/// A 640 x 480 scene: a leaf square (pixels 200..300 x 150..250) at 1 m with a hole (240..260 x 190..210)
/// through which a wall 3 m away shows; the wall fills the rest.
struct Scene {
  cp::CameraModel cam = cp::make_camera_model(intrinsics());
  cv::Mat depth = cv::Mat(480, 640, CV_16UC1, cv::Scalar(3000));
  cc::InstanceSet instances;
  Scene() {
    depth(cv::Rect(200, 150, 101, 101)).setTo(1000);
    depth(cv::Rect(240, 190, 21, 21)).setTo(3000);
    instances.image_width = 640;
    instances.image_height = 480;
    cc::Instance leaf;
    leaf.id = 7;
    leaf.object_class = cc::ObjectClass::kLeaf;
    leaf.contours = {{{200, 150}, {300, 150}, {300, 250}, {200, 250}}};
    instances.instances.push_back(leaf);
  }
  /// LiDAR-like points (already in the camera frame: T = identity) at every 5th pixel, from the depth image.
  std::vector<Eigen::Vector3f> points() const {
    std::vector<Eigen::Vector3f> pts;
    for (int v = 0; v < 480; v += 5) {
      for (int u = 0; u < 640; u += 5) {
        const float z = 0.001f * static_cast<float>(depth.at<uint16_t>(v, u));
        const Eigen::Vector2d xn = cp::undistort(cam, {u, v});
        pts.emplace_back(z * static_cast<float>(xn.x()), z * static_cast<float>(xn.y()), z);
      }
    }
    return pts;
  }
};

TEST(Screening, KeepsTheLeafAndDropsWhatShowsThroughIt) {
  Scene s;
  const cp::DepthRays rays(s.cam);
  const auto lidar = cp::project_points(s.points(), Eigen::Isometry3d::Identity(), s.cam);
  cp::ScreeningParams p;
  const auto r = cp::screen(lidar, s.depth, rays, s.instances, p);
  ASSERT_EQ(r.objects.size(), 1u);
  const auto& o = r.objects[0];
  EXPECT_EQ(o.instance_id, 7u);
  EXPECT_EQ(o.object_class, cc::ObjectClass::kLeaf);
  // LiDAR: 21 x 21 points on the 5-px grid in [200, 300]^2, 5 x 5 of them (240..260) through the hole.
  EXPECT_EQ(o.lidar_inside, 21u * 21u);
  EXPECT_EQ(o.lidar_points_m.size(), 21u * 21u - 25u);
  for (const auto& q : o.lidar_points_m) EXPECT_NEAR(q.z(), 1.0f, 1e-6f);
  // Depth on the 2-px grid: 51 x 51 pixels in the square, 11 x 11 in the hole.
  EXPECT_EQ(o.depth_inside, 51u * 51u);
  EXPECT_EQ(o.depth_points_m.size(), 51u * 51u - 121u);
  for (const auto& q : o.depth_points_m) EXPECT_NEAR(q.z(), 1.0f, 1e-6f);
  EXPECT_EQ(o.depth_clusters, 2u);
  EXPECT_EQ(r.depth_valid_pixels, 320u * 240u);
  // The LiDAR point and the depth pixel under it agree: both back-projections give the same 3D point.
  EXPECT_NEAR((o.lidar_points_m[0] - Eigen::Vector3f(rays.ray(200, 150).x(), rays.ray(200, 150).y(), 1.0f)).norm(), 0.0f, 1e-5f);
  // Without clustering every point inside stays.
  p.cluster = false;
  const auto raw = cp::screen(lidar, s.depth, rays, s.instances, p);
  EXPECT_EQ(raw.objects[0].lidar_points_m.size(), 21u * 21u);
  EXPECT_EQ(raw.objects[0].depth_points_m.size(), 51u * 51u);
}

TEST(Screening, OcclusionCheckDropsLidarPointsTheCameraDoesNotSeeThere) {
  Scene s;
  const cp::DepthRays rays(s.cam);
  // LiDAR points 3 m away behind the leaf's pixels (the camera sees the leaf at 1 m there), 2 in a depth hole.
  std::vector<Eigen::Vector3f> pts;
  for (int u = 202; u <= 232; u += 10) {
    const Eigen::Vector2d xn = cp::undistort(s.cam, {u, 160});
    pts.emplace_back(3.0f * static_cast<float>(xn.x()), 3.0f * static_cast<float>(xn.y()), 3.0f);
  }
  s.depth.at<uint16_t>(160, 222) = 0;
  s.depth.at<uint16_t>(160, 232) = 0;
  const auto lidar = cp::project_points(pts, Eigen::Isometry3d::Identity(), s.cam);
  cp::ScreeningParams p;
  p.cluster = false;
  p.lidar_depth_gate_m = 0.0;  // the occlusion check alone (the depth gate would drop all: they are 2 m off the leaf)
  auto o = cp::screen(lidar, s.depth, rays, s.instances, p).objects.at(0);
  EXPECT_EQ(o.lidar_inside, 4u);
  EXPECT_EQ(o.lidar_occluded, 2u);
  EXPECT_EQ(o.lidar_on_depth_hole, 2u);
  EXPECT_TRUE(o.lidar_points_m.empty());
  p.lidar_keep_on_depth_hole = true;
  EXPECT_EQ(cp::screen(lidar, s.depth, rays, s.instances, p).objects.at(0).lidar_points_m.size(), 2u);
  p.lidar_occlusion_gate_m = 0.0;  // no check
  EXPECT_EQ(cp::screen(lidar, s.depth, rays, s.instances, p).objects.at(0).lidar_points_m.size(), 4u);
  p.lidar_occlusion_gate_m = 2.5;  // a gate wider than the 2 m disagreement
  p.lidar_keep_on_depth_hole = false;
  EXPECT_EQ(cp::screen(lidar, s.depth, rays, s.instances, p).objects.at(0).lidar_points_m.size(), 2u);
  // Without valid depth the check cannot be made: every point in the contour stays (the depth gate neither).
  p = {};
  p.cluster = false;
  s.depth.setTo(0);
  EXPECT_EQ(cp::screen(lidar, s.depth, rays, s.instances, p).objects.at(0).lidar_points_m.size(), 4u);
}

TEST(Screening, DepthAllZeroGivesNoDepthPoints) {
  Scene s;
  s.depth.setTo(0);
  const cp::DepthRays rays(s.cam);
  const auto r = cp::screen(cp::ImagePoints{}, s.depth, rays, s.instances, cp::ScreeningParams{});
  EXPECT_EQ(r.depth_valid_pixels, 0u);
  ASSERT_EQ(r.objects.size(), 1u);
  EXPECT_TRUE(r.objects[0].depth_points_m.empty());
  EXPECT_TRUE(r.objects[0].lidar_points_m.empty());
}

TEST(Screening, InstanceWithoutContourIsCountedAndEmpty) {
  Scene s;
  s.instances.instances[0].contours.clear();
  const cp::DepthRays rays(s.cam);
  const auto lidar = cp::project_points(s.points(), Eigen::Isometry3d::Identity(), s.cam);
  const auto r = cp::screen(lidar, s.depth, rays, s.instances, cp::ScreeningParams{});
  EXPECT_EQ(r.instances_without_contour, 1u);
  EXPECT_TRUE(r.objects[0].lidar_points_m.empty());
  EXPECT_TRUE(r.objects[0].depth_points_m.empty());
}

TEST(Screening, MismatchedInputsThrowWithTheirCodes) {
  Scene s;
  const cp::DepthRays rays(s.cam);
  cv::Mat small(240, 320, CV_16UC1, cv::Scalar(1000));
  EXPECT_EQ(code_of([&] { cp::screen({}, small, rays, s.instances, {}); }), ProjectionErrorCode::kDepthMismatch);
  cv::Mat rgb(480, 640, CV_8UC3);
  EXPECT_EQ(code_of([&] { cp::screen({}, rgb, rays, s.instances, {}); }), ProjectionErrorCode::kDepthMismatch);
  auto other = s.instances;
  other.image_width = 320;
  EXPECT_EQ(code_of([&] { cp::screen({}, s.depth, rays, other, {}); }), ProjectionErrorCode::kInstanceMismatch);
  cp::ScreeningParams bad;
  bad.depth_max_m = 0.1;
  EXPECT_EQ(code_of([&] { cp::screen({}, s.depth, rays, s.instances, bad); }), ProjectionErrorCode::kBadParameter);
  bad = {};
  bad.main_cluster = "biggest";
  EXPECT_EQ(code_of([&] { cp::screen({}, s.depth, rays, s.instances, bad); }), ProjectionErrorCode::kBadParameter);
}

TEST(Screening, MetricDepthAndNoDepthImage) {
  Scene s;
  cv::Mat metres;
  s.depth.convertTo(metres, CV_32FC1, 0.001);
  metres.at<float>(200, 220) = std::nanf("");  // a NaN pixel is no measurement
  const cp::DepthRays rays(s.cam);
  const auto r = cp::screen({}, metres, rays, s.instances, cp::ScreeningParams{});
  EXPECT_EQ(r.objects[0].depth_inside, 51u * 51u - 1u);
  const auto none = cp::screen({}, cv::Mat(), rays, s.instances, cp::ScreeningParams{});
  EXPECT_TRUE(none.objects[0].depth_points_m.empty());
}

// lab_ranging_points point 1: a leaf nearer than the depth camera's near limit has no valid depth, and the LiDAR
// does not hit it; its contour, 2 px too wide on one side (the segmentation's boundary error), lets in a strip
// of the wall 3 m behind. The depth there and the LiDAR points on it agree, so the occlusion check keeps them
// and the main cluster is the wall: the leaf would be ranged 3 m away.
TEST(Screening, ObjectTheDepthCameraDidNotMeasureGetsNoPointsFromBeyondItsEdge) {
  Scene s;
  s.depth(cv::Rect(200, 150, 101, 101)).setTo(0);  // the leaf, nearer than the near limit
  s.instances.instances[0].contours = {{{200, 150}, {302, 150}, {302, 250}, {200, 250}}};
  // Stride-2 grid in the contour: u = 200..302 (52) x v = 150..250 (51); valid: the wall strip u = 302 (51).
  // Its interior (2 px in from the outline): u = 202..300 (50) x v = 152..248 (49), none valid.
  const std::size_t strip = 51u, interior = 50u * 49u;
  // LiDAR points on the wall, 3 m away: along the strip (u = 302, every 10th row) and behind the leaf (u = 250).
  std::vector<Eigen::Vector3f> pts;
  for (int u : {302, 250}) {
    for (int v = 150; v <= 250; v += 10) {
      const Eigen::Vector2d xn = cp::undistort(s.cam, {u, v});
      pts.emplace_back(3.0f * static_cast<float>(xn.x()), 3.0f * static_cast<float>(xn.y()), 3.0f);
    }
  }
  const cp::DepthRays rays(s.cam);
  const auto lidar = cp::project_points(pts, Eigen::Isometry3d::Identity(), s.cam);
  ASSERT_EQ(lidar.pixels_px.size(), 22u);

  // Without the coverage rule (min_depth_coverage 0): the wall strip is what the leaf gets, from both sensors.
  cp::ScreeningParams off;
  off.min_depth_coverage = 0.0;
  off.lidar_depth_gate_m = 0.0;  // the rules before this one
  off.lidar_min_points = 1;
  const auto before = cp::screen(lidar, s.depth, rays, s.instances, off).objects.at(0);
  EXPECT_FALSE(before.depth_unmeasured);
  EXPECT_EQ(before.depth_interior_pixels, 0u);  // not computed with the rule off
  EXPECT_EQ(before.depth_inside, strip);
  ASSERT_EQ(before.depth_points_m.size(), strip);  // 15 mm apart at 3 m: one cluster above depth_min_points
  for (const auto& q : before.depth_points_m) EXPECT_NEAR(q.z(), 3.0f, 1e-6f);
  EXPECT_EQ(before.lidar_on_depth_hole, 11u);  // the points behind the leaf
  EXPECT_EQ(before.lidar_occluded, 0u);         // the strip's 11: the depth agrees with them
  // 10 rows apart at 3 m (75 mm > 5 cm) each is its own cluster; the main one (tie: the first) is one point.
  ASSERT_EQ(before.lidar_points_m.size(), 1u);
  EXPECT_NEAR(before.lidar_points_m[0].z(), 3.0f, 1e-6f);

  // With it (defaults): valid depth on 0 of the 2450 interior pixels (< 5 %): the depth camera did not measure it.
  const auto after = cp::screen(lidar, s.depth, rays, s.instances, cp::ScreeningParams{}).objects.at(0);
  EXPECT_TRUE(after.depth_unmeasured);
  EXPECT_EQ(after.depth_interior_pixels, interior);
  EXPECT_EQ(after.depth_interior_valid, 0u);
  EXPECT_EQ(after.depth_inside, strip);  // counted, then dropped
  EXPECT_TRUE(after.depth_points_m.empty());
  EXPECT_EQ(after.lidar_inside, 22u);
  EXPECT_EQ(after.lidar_on_depth_hole, 22u);  // no depth vouches for any of them
  EXPECT_EQ(after.lidar_occluded, 0u);
  EXPECT_TRUE(after.lidar_points_m.empty());
  EXPECT_TRUE(after.lidar_source_index.empty());
  // lidar_keep_on_depth_hole keeps them all, as it keeps any point on a depth hole.
  cp::ScreeningParams keep;
  keep.lidar_keep_on_depth_hole = true;
  keep.cluster = false;
  EXPECT_EQ(cp::screen(lidar, s.depth, rays, s.instances, keep).objects.at(0).lidar_points_m.size(), 22u);

  // Even with a rim of 2 px all round (the contour grown by 2 px): 0 valid in the interior, as before.
  auto grown = s.instances;
  grown.instances[0].contours = {{{198, 148}, {302, 148}, {302, 252}, {198, 252}}};
  const auto wide = cp::screen(lidar, s.depth, rays, grown, cp::ScreeningParams{}).objects.at(0);
  EXPECT_EQ(wide.depth_interior_pixels, 51u * 51u);  // u = 200..300 x v = 150..250: the leaf itself
  EXPECT_EQ(wide.depth_interior_valid, 0u);
  EXPECT_TRUE(wide.depth_unmeasured);
  EXPECT_TRUE(wide.depth_points_m.empty());
  EXPECT_TRUE(wide.lidar_points_m.empty());

  // Half of the leaf beyond the near limit (v >= 200 at 1 m): 25 x 50 of the interior valid (51 %), measured; it
  // keeps its own depth points.
  s.depth(cv::Rect(200, 200, 101, 51)).setTo(1000);
  const auto half = cp::screen(lidar, s.depth, rays, s.instances, cp::ScreeningParams{}).objects.at(0);
  EXPECT_FALSE(half.depth_unmeasured);
  EXPECT_EQ(half.depth_interior_valid, 25u * 50u);
  EXPECT_EQ(half.depth_inside, strip + 51u * 26u);  // rows 200..250: 26 on the grid, u = 200..300: 51
  EXPECT_EQ(half.depth_points_m.size(), 51u * 26u);  // the main cluster: the leaf half, not the strip
  for (const auto& q : half.depth_points_m) EXPECT_NEAR(q.z(), 1.0f, 1e-6f);
  // The LiDAR's wall points behind the leaf half are occluded there (the camera sees the leaf at 1 m).
  EXPECT_EQ(half.lidar_occluded, 6u);  // u = 250, v = 200..250

  // The threshold is validated.
  cp::ScreeningParams bad;
  bad.min_depth_coverage = 1.5;
  EXPECT_EQ(code_of([&] { cp::screen({}, s.depth, rays, s.instances, bad); }), ProjectionErrorCode::kBadParameter);
}

/// LiDAR points at pixels (u, v) on a surface `z_m` away (on the rays of those pixels: the camera frame's T = I).
std::vector<Eigen::Vector3f> on_rays(const cp::CameraModel& cam, const std::vector<std::pair<int, int>>& px, float z_m) {
  std::vector<Eigen::Vector3f> pts;
  for (const auto& [u, v] : px) {
    const Eigen::Vector2d xn = cp::undistort(cam, {u, v});
    pts.emplace_back(z_m * static_cast<float>(xn.x()), z_m * static_cast<float>(xn.y()), z_m);
  }
  return pts;
}

/// The field's failure (docs/results.md, "Ranging — field row"): a merged leaf at 1 m of three fragments — a bar
/// (v 200..250) and two columns on it (u 200..239, 261..300; v 150..199) — whose outline, the closing, is the whole
/// square: the notch between the columns (u 240..260, v 150..199) is gap fill, and the wall 3 m behind shows
/// through it. There both sensors see the wall and agree, so the occlusion check keeps the LiDAR points on it.
struct GapFilledLeaf {
  Scene s;
  std::vector<Eigen::Vector3f> leaf_run, leaf_pair, strays;
  GapFilledLeaf() {
    s.depth.setTo(3000);
    s.depth(cv::Rect(200, 200, 101, 51)).setTo(1000);
    s.depth(cv::Rect(200, 150, 40, 50)).setTo(1000);
    s.depth(cv::Rect(261, 150, 40, 50)).setTo(1000);
    cc::Instance& leaf = s.instances.instances[0];
    leaf.fragment_ids = {7, 8, 9};
    leaf.box = cv::Rect(200, 150, 101, 101);
    leaf.mask = cv::Mat(101, 101, CV_8UC1, cv::Scalar(1));  // the bar: fragment 7
    leaf.mask(cv::Rect(0, 0, 40, 50)).setTo(2);
    leaf.mask(cv::Rect(61, 0, 40, 50)).setTo(3);
    leaf.mask(cv::Rect(40, 0, 21, 50)).setTo(255);  // the filled gap
    // Its own LiDAR points: a run of 4 on the bar (ring at v 230; 4 px = 8 mm apart at 1 m) and a pair on the left
    // column (ring at v 170, 15 cm above: another cluster). 5 strays on the wall in the notch (2.4 cm apart at 3 m).
    leaf_run = on_rays(s.cam, {{272, 230}, {276, 230}, {280, 230}, {284, 230}}, 1.0f);
    leaf_pair = on_rays(s.cam, {{210, 170}, {214, 170}}, 1.0f);
    strays = on_rays(s.cam, {{242, 160}, {246, 160}, {250, 160}, {254, 160}, {258, 160}}, 3.0f);
  }
  cp::ImagePoints lidar() const {
    std::vector<Eigen::Vector3f> all = leaf_run;
    all.insert(all.end(), leaf_pair.begin(), leaf_pair.end());
    all.insert(all.end(), strays.begin(), strays.end());
    return cp::project_points(all, Eigen::Isometry3d::Identity(), s.cam);
  }
};

TEST(Screening, DepthGateDropsBackgroundPointsInTheGapFillAndKeepsTheLeafsOwn) {
  const GapFilledLeaf g;
  const cp::DepthRays rays(g.s.cam);
  const auto lidar = g.lidar();
  ASSERT_EQ(lidar.pixels_px.size(), 11u);
  // Before the rule (gate off, minimum 1): all 11 pass the occlusion check, and the strays are the largest cluster:
  // the leaf would be ranged 3 m away.
  cp::ScreeningParams before;
  before.lidar_depth_gate_m = 0.0;
  before.lidar_min_points = 1;
  const auto b = cp::screen(lidar, g.s.depth, rays, g.s.instances, before).objects.at(0);
  EXPECT_EQ(b.lidar_inside, 11u);
  EXPECT_EQ(b.lidar_occluded, 0u);
  EXPECT_EQ(b.lidar_clusters, 3u);
  ASSERT_EQ(b.lidar_points_m.size(), 5u);
  for (const auto& q : b.lidar_points_m) EXPECT_NEAR(q.z(), 3.0f, 1e-6f);
  // The depth's main cluster is the leaf (the U at 1 m: 51 x 26 + 2 x 20 x 25 grid pixels), the notch's wall another.
  EXPECT_EQ(b.depth_clusters, 2u);
  ASSERT_EQ(b.depth_points_m.size(), 51u * 26u + 2u * 20u * 25u);

  // Defaults: the strays lie 2 m outside the kept depth's Z_C range (1 m; gate 5 cm) and go; of the leaf's own
  // clusters the run on the bar is the main one (the largest).
  const auto d = cp::screen(lidar, g.s.depth, rays, g.s.instances, cp::ScreeningParams{}).objects.at(0);
  EXPECT_EQ(d.lidar_off_depth, 5u);
  EXPECT_EQ(d.lidar_without_depth, 0u);
  EXPECT_EQ(d.lidar_clusters, 2u);
  ASSERT_EQ(d.lidar_points_m.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR((d.lidar_points_m[i] - g.leaf_run[i]).norm(), 0.0f, 1e-5f);
  EXPECT_EQ(d.lidar_source_index, (std::vector<uint32_t>{0, 1, 2, 3}));

  // The gate widens the kept depth's Z_C range (here exactly 1 m) by 5 cm: a point 4 cm behind the leaf stays, one
  // 6 cm behind goes, one 6 cm in front too (lidar_min_points 1: a single point may be a main cluster).
  cp::ScreeningParams raw;
  raw.lidar_min_points = 1;
  const auto behind = [&](float dz) {
    auto pts = on_rays(g.s.cam, {{280, 240}}, 1.0f + dz);
    return cp::screen(cp::project_points(pts, Eigen::Isometry3d::Identity(), g.s.cam), g.s.depth, rays,
                      g.s.instances, raw).objects.at(0).lidar_points_m.size();
  };
  EXPECT_EQ(behind(0.04f), 1u);
  EXPECT_EQ(behind(0.06f), 0u);
  EXPECT_EQ(behind(-0.06f), 0u);

  // The gap-fill rule alone (gate off, minimum 1) drops the strays too: they lie on label 255.
  cp::ScreeningParams gap = before;
  gap.lidar_drop_on_gap_fill = true;
  const auto f = cp::screen(lidar, g.s.depth, rays, g.s.instances, gap).objects.at(0);
  EXPECT_EQ(f.lidar_on_gap_fill, 5u);
  ASSERT_EQ(f.lidar_points_m.size(), 4u);
  for (const auto& q : f.lidar_points_m) EXPECT_NEAR(q.z(), 1.0f, 1e-6f);
  // ... but only on a merged leaf's label mask: without fragment_ids the mask is a plain one (255 = inside).
  auto plain = g.s.instances;
  plain.instances[0].fragment_ids.clear();
  EXPECT_EQ(cp::screen(lidar, g.s.depth, rays, plain, gap).objects.at(0).lidar_on_gap_fill, 0u);

  // Validated.
  cp::ScreeningParams bad;
  bad.lidar_depth_gate_m = -0.1;
  EXPECT_EQ(code_of([&] { cp::screen({}, g.s.depth, rays, g.s.instances, bad); }), ProjectionErrorCode::kBadParameter);
}

// A small far leaf whose depth is mostly holes: its contour (u 400..409, v 100..109, too small for the coverage rule
// to judge) holds valid depth only on a rim column of the wall behind (u 408: 5 grid pixels, fewer than
// depth_min_points), and 3 LiDAR points on that wall which the occlusion check passes.
TEST(Screening, ObjectWithoutDepthClusterGetsNoLidarPoints) {
  Scene s;
  cc::Instance small;
  small.id = 9;
  small.object_class = cc::ObjectClass::kLeaf;
  small.contours = {{{400, 100}, {409, 100}, {409, 109}, {400, 109}}};
  s.instances.instances = {small};
  s.depth(cv::Rect(400, 100, 10, 10)).setTo(0);
  s.depth(cv::Rect(408, 100, 1, 10)).setTo(3000);
  const auto lidar = cp::project_points(on_rays(s.cam, {{408, 101}, {408, 104}, {408, 107}}, 3.0f),
                                        Eigen::Isometry3d::Identity(), s.cam);
  const cp::DepthRays rays(s.cam);
  const auto o = cp::screen(lidar, s.depth, rays, s.instances, cp::ScreeningParams{}).objects.at(0);
  EXPECT_FALSE(o.depth_unmeasured);
  EXPECT_EQ(o.depth_interior_pixels, 9u);  // 3 x 3 grid pixels, fewer than depth_min_points: not judged
  EXPECT_EQ(o.depth_inside, 5u);
  EXPECT_TRUE(o.depth_points_m.empty());  // 5 < depth_min_points
  EXPECT_EQ(o.lidar_inside, 3u);
  EXPECT_EQ(o.lidar_occluded, 0u);
  EXPECT_EQ(o.lidar_without_depth, 3u);
  EXPECT_TRUE(o.lidar_points_m.empty());
  // Before the rule (gate off) the 3 wall points were the object; lidar_keep_without_depth_cluster keeps them too.
  cp::ScreeningParams off;
  off.lidar_depth_gate_m = 0.0;
  EXPECT_EQ(cp::screen(lidar, s.depth, rays, s.instances, off).objects.at(0).lidar_points_m.size(), 3u);
  cp::ScreeningParams keep;
  keep.lidar_keep_without_depth_cluster = true;
  const auto k = cp::screen(lidar, s.depth, rays, s.instances, keep).objects.at(0);
  EXPECT_EQ(k.lidar_without_depth, 0u);
  EXPECT_EQ(k.lidar_points_m.size(), 3u);
  // A frame without valid depth (a failed camera): no gate, the LiDAR measures alone.
  s.depth.setTo(0);
  EXPECT_EQ(cp::screen(lidar, s.depth, rays, s.instances, cp::ScreeningParams{}).objects.at(0).lidar_points_m.size(), 3u);
  EXPECT_EQ(cp::screen(lidar, cv::Mat(), rays, s.instances, cp::ScreeningParams{}).objects.at(0).lidar_points_m.size(), 3u);
}

// A main LiDAR cluster smaller than lidar_min_points (2) leaves the object without LiDAR points: a lone return is no
// surface; one ring's run across a leaf holds more (0.2 deg steps: 0.5-0.9 cm at 1.5-2.5 m).
TEST(Screening, LidarClusterSmallerThanTheMinimumIsDropped) {
  Scene s;
  const cp::DepthRays rays(s.cam);
  const auto at = [&s](const std::vector<std::pair<int, int>>& px) {
    return cp::project_points(on_rays(s.cam, px, 1.0f), Eigen::Isometry3d::Identity(), s.cam);
  };
  const auto lone = at({{210, 170}}), pair = at({{210, 170}, {214, 170}});
  // A lone point and a pair 15 cm apart (two rings at 1 m): two clusters of one.
  const auto apart = at({{210, 170}, {210, 230}});
  cp::ScreeningParams p;
  ASSERT_EQ(p.lidar_min_points, 2);
  const auto o = cp::screen(lone, s.depth, rays, s.instances, p).objects.at(0);
  EXPECT_EQ(o.lidar_inside, 1u);
  EXPECT_EQ(o.lidar_off_depth, 0u);
  EXPECT_EQ(o.lidar_clusters, 1u);
  EXPECT_TRUE(o.lidar_points_m.empty());
  EXPECT_TRUE(o.lidar_source_index.empty());
  const auto a = cp::screen(apart, s.depth, rays, s.instances, p).objects.at(0);
  EXPECT_EQ(a.lidar_clusters, 2u);
  EXPECT_TRUE(a.lidar_points_m.empty());
  EXPECT_EQ(cp::screen(pair, s.depth, rays, s.instances, p).objects.at(0).lidar_points_m.size(), 2u);
  p.lidar_min_points = 3;
  EXPECT_TRUE(cp::screen(pair, s.depth, rays, s.instances, p).objects.at(0).lidar_points_m.empty());
  p.lidar_min_points = 1;
  EXPECT_EQ(cp::screen(lone, s.depth, rays, s.instances, p).objects.at(0).lidar_points_m.size(), 1u);
}

TEST(Screening, ObjectSeenThroughOnAFifthOfItsInteriorIsUnmeasured) {
  // A leaf nearer than the near limit (no depth) with the wall 3 m behind showing through a gap over ~20 % of its
  // interior: with the first rule (5 %) the wall is ranged as the leaf, with the default 25 % the leaf is unmeasured.
  Scene s;
  s.depth(cv::Rect(200, 150, 101, 101)).setTo(0);
  s.depth(cv::Rect(200, 150, 101, 20)).setTo(3000);  // rows 150..169: the interior rows 152..169 of 152..248
  const cp::DepthRays rays(s.cam);
  const cp::ImagePoints no_lidar;
  cp::ScreeningParams p;
  ASSERT_EQ(p.min_depth_coverage, 0.25);
  const auto o = cp::screen(no_lidar, s.depth, rays, s.instances, p).objects.at(0);
  ASSERT_GT(o.depth_interior_pixels, 0u);
  const double coverage = static_cast<double>(o.depth_interior_valid) / static_cast<double>(o.depth_interior_pixels);
  EXPECT_GT(coverage, 0.15);
  EXPECT_LT(coverage, 0.25);
  EXPECT_TRUE(o.depth_unmeasured);
  EXPECT_TRUE(o.depth_points_m.empty());
  p.min_depth_coverage = 0.05;
  const auto old = cp::screen(no_lidar, s.depth, rays, s.instances, p).objects.at(0);
  EXPECT_FALSE(old.depth_unmeasured);
  ASSERT_FALSE(old.depth_points_m.empty());
  for (const auto& q : old.depth_points_m) EXPECT_NEAR(q.z(), 3.0f, 1e-3f);  // the wall, as the leaf
}

TEST(Screening, DepthClusteringDistanceGrowsWithTheDepthNoise) {
  // The leaf square at 2 m with the D435's noise there (sigma = 0.005 z^2 = 2 cm, per pixel), a wall 30 cm behind
  // it through the hole: a fixed 2 cm breaks the leaf into many clusters and keeps a part; max(2 cm, 0.0125 z^2)
  // = 5 cm keeps the whole leaf and still none of the wall.
  Scene s;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 20.0);  // [mm]
  for (int v = 150; v <= 250; ++v) {
    for (int u = 200; u <= 300; ++u) {
      const bool hole = u >= 240 && u <= 260 && v >= 190 && v <= 210;
      s.depth.at<uint16_t>(v, u) = static_cast<uint16_t>(hole ? 2300.0 : std::lround(2000.0 + noise(rng)));
    }
  }
  const cp::DepthRays rays(s.cam);
  const cp::ImagePoints no_lidar;
  cp::ScreeningParams p;
  ASSERT_EQ(p.depth_cluster_tolerance_m, 0.02);
  ASSERT_EQ(p.depth_cluster_tolerance_per_m2, 0.0125);
  const std::size_t leaf = 51u * 51u - 121u;
  const auto o = cp::screen(no_lidar, s.depth, rays, s.instances, p).objects.at(0);
  EXPECT_NEAR(o.depth_cluster_tolerance_m, 0.0125 * 2.0 * 2.0, 0.0125 * 4.0 * 0.01);  // median z within 0.5 %
  EXPECT_GE(o.depth_points_m.size(), leaf * 99 / 100);
  for (const auto& q : o.depth_points_m) EXPECT_LT(q.z(), 2.2f);  // no wall point
  p.depth_cluster_tolerance_per_m2 = 0.0;
  const auto fixed = cp::screen(no_lidar, s.depth, rays, s.instances, p).objects.at(0);
  EXPECT_EQ(fixed.depth_cluster_tolerance_m, 0.02);
  EXPECT_GT(fixed.depth_clusters, 10u);
  EXPECT_LT(fixed.depth_points_m.size(), leaf * 95 / 100);  // the giant component keeps most, ~100 clusters split off
  std::cout << "kept of " << leaf << " leaf pixels: " << o.depth_points_m.size() << " (" << o.depth_clusters
            << " clusters, r " << o.depth_cluster_tolerance_m << " m), fixed 2 cm " << fixed.depth_points_m.size()
            << " (" << fixed.depth_clusters << " clusters)\n";
}

// ---- transform tree ---------------------------------------------------------------------------------

Eigen::Isometry3d pose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

TEST(TransformTree, LooksUpThroughTheCommonParent) {
  cp::TransformTree tree;
  const auto T_base_lidar = pose(0.1, 0.0, 0.46, 0.0);
  const auto T_base_camera = pose(0.2, 0.0, 0.38, 0.3);
  tree.set("base_link", "lidar_link", T_base_lidar);
  tree.set("base_link", "camera", T_base_camera);
  const auto T = tree.lookup("camera", "lidar_link");
  ASSERT_TRUE(T.has_value());
  EXPECT_TRUE(T->isApprox(T_base_camera.inverse() * T_base_lidar, 1e-12));
  EXPECT_TRUE(tree.lookup("lidar_link", "base_link")->isApprox(T_base_lidar.inverse(), 1e-12));
  EXPECT_TRUE(tree.lookup("base_link", "camera")->isApprox(T_base_camera, 1e-12));
  EXPECT_TRUE(tree.lookup("camera", "camera")->isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_FALSE(tree.lookup("camera", "unknown").has_value());
  EXPECT_FALSE(tree.lookup("unknown", "camera").has_value());
}

TEST(TransformTree, ChainsAndReplacesAndSurvivesLoops) {
  cp::TransformTree tree;
  tree.set("base_link", "camera_link", pose(0.2, 0, 0.38, 0));
  tree.set("camera_link", "optical", pose(0, 0.015, 0, 0.1));
  tree.set("base_link", "lidar_link", pose(0.1, 0, 0.46, 0));
  const auto T = tree.lookup("optical", "lidar_link");
  ASSERT_TRUE(T.has_value());
  EXPECT_TRUE(T->isApprox((pose(0.2, 0, 0.38, 0) * pose(0, 0.015, 0, 0.1)).inverse() * pose(0.1, 0, 0.46, 0), 1e-12));
  tree.set("base_link", "lidar_link", pose(0.3, 0, 0.46, 0));  // replaced
  EXPECT_NEAR(tree.lookup("base_link", "lidar_link")->translation().x(), 0.3, 1e-12);
  tree.set("optical", "base_link", pose(0, 0, 0, 0));  // a loop
  EXPECT_FALSE(tree.lookup("lidar_link", "camera_link").has_value());
  EXPECT_THROW(tree.set("a", "a", pose(0, 0, 0, 0)), std::invalid_argument);
  Eigen::Isometry3d nan = pose(0, 0, 0, 0);
  nan.translation().x() = std::nan("");
  EXPECT_THROW(tree.set("a", "b", nan), std::invalid_argument);
}

}  // namespace
