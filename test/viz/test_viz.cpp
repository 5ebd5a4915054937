// The image library (cornfusion_viz): colours of known inputs, pixel positions of known points, PNG
// round trips and the errors for wrong inputs. Everything here is deterministic (no randomness).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cornfusion/viz/birds_eye.hpp"
#include "cornfusion/viz/channels.hpp"
#include "cornfusion/viz/colormap.hpp"
#include "cornfusion/viz/depth.hpp"
#include "cornfusion/viz/instances.hpp"
#include "cornfusion/viz/overlay.hpp"
#include "cornfusion/viz/png.hpp"
#include "cornfusion/viz/tiles.hpp"

namespace viz = cornfusion::viz;
namespace fs = std::filesystem;

namespace {

double distance(const cv::Vec3b& a, const cv::Vec3b& b) {
  double sum = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double d = static_cast<double>(a[k]) - static_cast<double>(b[k]);
    sum += d * d;
  }
  return std::sqrt(sum);
}

bool images_equal(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

/// Expects `call` to throw std::invalid_argument whose message contains every one of `parts`.
template <typename F>
void expect_invalid_argument(F&& call, const std::vector<std::string>& parts) {
  try {
    call();
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    for (const std::string& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

/// HSV of a (B, G, R) colour: hue in degrees [0, 360), saturation and value in [0, 1].
cv::Vec3d hsv_of(const cv::Vec3b& bgr) {
  cv::Mat one(1, 1, CV_8UC3, cv::Scalar(bgr[0], bgr[1], bgr[2])), hsv;
  cv::cvtColor(one, hsv, cv::COLOR_BGR2HSV_FULL);
  const cv::Vec3b h = hsv.at<cv::Vec3b>(0, 0);
  return {h[0] * 360.0 / 256.0, h[1] / 255.0, h[2] / 255.0};
}

/// A scratch folder of this test process, removed at the end of the test.
struct ScratchDir {
  fs::path path;
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path = fs::temp_directory_path() /
           ("cornfusion_test_viz_" + std::to_string(::getpid()) + "_" + info->name());
    fs::create_directories(path);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

}  // namespace

// ---- colormap and depth_to_color -----------------------------------------------------------------

struct DepthCase {
  viz::Colormap colormap;
  int depth_type;  // CV_16UC1 (mm) or CV_32FC1 (m)
};

class DepthEnds : public ::testing::TestWithParam<DepthCase> {};

TEST_P(DepthEnds, MinAndMaxGetTheColormapEnds) {
  const DepthCase c = GetParam();
  cv::Mat depth(1, 4, c.depth_type);
  if (c.depth_type == CV_16UC1) {
    depth.at<uint16_t>(0, 0) = 500, depth.at<uint16_t>(0, 1) = 4500;  // the ends
    depth.at<uint16_t>(0, 2) = 300, depth.at<uint16_t>(0, 3) = 9000;  // outside: clamped
  } else {
    depth.at<float>(0, 0) = 0.5f, depth.at<float>(0, 1) = 4.5f;
    depth.at<float>(0, 2) = 0.3f, depth.at<float>(0, 3) = 9.0f;
  }
  viz::DepthColorOptions options;
  options.colormap = c.colormap;
  const cv::Mat color = viz::depth_to_color(depth, 0.5, 4.5, options);
  ASSERT_EQ(color.type(), CV_8UC3);
  ASSERT_EQ(color.size(), depth.size());
  // The same colours as OpenCV's own applyColorMap of 0 and 255.
  cv::Mat ends(1, 2, CV_8UC1), expected;
  ends.at<uint8_t>(0, 0) = 0, ends.at<uint8_t>(0, 1) = 255;
  cv::applyColorMap(ends, expected, c.colormap == viz::Colormap::kTurbo ? cv::COLORMAP_TURBO : cv::COLORMAP_VIRIDIS);
  EXPECT_EQ(color.at<cv::Vec3b>(0, 0), expected.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(color.at<cv::Vec3b>(0, 1), expected.at<cv::Vec3b>(0, 1));
  EXPECT_EQ(color.at<cv::Vec3b>(0, 2), expected.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(color.at<cv::Vec3b>(0, 3), expected.at<cv::Vec3b>(0, 1));
  EXPECT_EQ(viz::colormap_bgr(c.colormap, 0.0), expected.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(viz::colormap_bgr(c.colormap, 1.0), expected.at<cv::Vec3b>(0, 1));
}

INSTANTIATE_TEST_SUITE_P(MapsAndTypes, DepthEnds,
                         ::testing::Values(DepthCase{viz::Colormap::kTurbo, CV_16UC1},
                                           DepthCase{viz::Colormap::kTurbo, CV_32FC1},
                                           DepthCase{viz::Colormap::kViridis, CV_16UC1},
                                           DepthCase{viz::Colormap::kViridis, CV_32FC1}));

TEST(Colormap, TurboRunsFromBlueToRed) {
  const cv::Vec3b lo = viz::colormap_bgr(viz::Colormap::kTurbo, 0.0);
  const cv::Vec3b hi = viz::colormap_bgr(viz::Colormap::kTurbo, 1.0);
  EXPECT_GT(lo[0], lo[2]);  // B > R near
  EXPECT_GT(hi[2], hi[0]);  // R > B far
  EXPECT_EQ(viz::colormap_bgr(viz::Colormap::kTurbo, -3.0), lo);
  EXPECT_EQ(viz::colormap_bgr(viz::Colormap::kTurbo, std::nan("")), lo);
}

TEST(DepthToColor, MidRangeMapsLinearly) {
  cv::Mat depth(1, 1, CV_16UC1, cv::Scalar(2000));  // 2 m of [1, 3]: t = 0.5
  EXPECT_EQ(viz::depth_to_color(depth, 1.0, 3.0).at<cv::Vec3b>(0, 0),
            viz::colormap_bgr(viz::Colormap::kTurbo, 0.5));
  depth.at<uint16_t>(0, 0) = 1500;
  EXPECT_EQ(viz::depth_to_color(depth, 1.0, 3.0).at<cv::Vec3b>(0, 0),
            viz::colormap_bgr(viz::Colormap::kTurbo, 0.25));
}

TEST(DepthToColor, InvalidPixelsAreBlack) {
  const cv::Vec3b black(0, 0, 0);
  cv::Mat mm(1, 2, CV_16UC1);
  mm.at<uint16_t>(0, 0) = 0, mm.at<uint16_t>(0, 1) = 1000;
  const cv::Mat c16 = viz::depth_to_color(mm, 0.5, 2.0);
  EXPECT_EQ(c16.at<cv::Vec3b>(0, 0), black);
  EXPECT_NE(c16.at<cv::Vec3b>(0, 1), black);

  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<float> values{0.0f, nan, inf, -inf, -1.0f, 1.0f};
  cv::Mat m(1, static_cast<int>(values.size()), CV_32FC1);
  for (int i = 0; i < m.cols; ++i) m.at<float>(0, i) = values[static_cast<std::size_t>(i)];
  const cv::Mat c32 = viz::depth_to_color(m, 0.5, 2.0);
  for (int i = 0; i < m.cols - 1; ++i) {
    EXPECT_EQ(c32.at<cv::Vec3b>(0, i), black) << "value " << values[static_cast<std::size_t>(i)];
  }
  EXPECT_NE(c32.at<cv::Vec3b>(0, m.cols - 1), black);
}

TEST(DepthToColor, ReverseSwapsTheEnds) {
  cv::Mat depth(1, 2, CV_32FC1);
  depth.at<float>(0, 0) = 1.0f, depth.at<float>(0, 1) = 3.0f;
  viz::DepthColorOptions options;
  options.reverse = true;
  const cv::Mat color = viz::depth_to_color(depth, 1.0, 3.0, options);
  EXPECT_EQ(color.at<cv::Vec3b>(0, 0), viz::colormap_bgr(viz::Colormap::kTurbo, 1.0));
  EXPECT_EQ(color.at<cv::Vec3b>(0, 1), viz::colormap_bgr(viz::Colormap::kTurbo, 0.0));
}

TEST(DepthToColor, LegendIsAStripOnTheRightAndLeavesTheImageAlone) {
  cv::Mat depth(120, 80, CV_16UC1);
  for (int r = 0; r < depth.rows; ++r) depth.row(r).setTo(cv::Scalar(500 + 25 * r));
  viz::DepthColorOptions options;
  const cv::Mat plain = viz::depth_to_color(depth, 0.5, 3.5, options);
  options.legend = true;
  const cv::Mat with = viz::depth_to_color(depth, 0.5, 3.5, options);
  ASSERT_EQ(with.rows, depth.rows);
  ASSERT_EQ(with.cols, depth.cols + options.legend_width_px);
  EXPECT_TRUE(images_equal(with.colRange(0, depth.cols), plain));
  // The bar shows the far colour at its top and the near colour at its bottom.
  const int bar_col = depth.cols + 8;
  EXPECT_LT(distance(with.at<cv::Vec3b>(6, bar_col), viz::colormap_bgr(viz::Colormap::kTurbo, 1.0)), 8.0);
  EXPECT_LT(distance(with.at<cv::Vec3b>(depth.rows - 7, bar_col), viz::colormap_bgr(viz::Colormap::kTurbo, 0.0)), 8.0);
}

TEST(DepthToColor, EmptyGivesEmpty) { EXPECT_TRUE(viz::depth_to_color(cv::Mat(), 0.5, 2.0).empty()); }

TEST(DepthToColor, WrongTypeThrowsNamingFunctionAndType) {
  const cv::Mat gray(4, 4, CV_8UC1, cv::Scalar(1));
  expect_invalid_argument([&] { viz::depth_to_color(gray, 0.5, 2.0); }, {"depth_to_color", "CV_8UC1"});
  const cv::Mat rgb(4, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  expect_invalid_argument([&] { viz::depth_to_color(rgb, 0.5, 2.0); }, {"depth_to_color", "CV_8UC3"});
}

TEST(DepthToColor, BadRangeThrows) {
  const cv::Mat depth(2, 2, CV_16UC1, cv::Scalar(1000));
  expect_invalid_argument([&] { viz::depth_to_color(depth, 2.0, 2.0); }, {"depth_to_color", "min_m"});
  expect_invalid_argument([&] { viz::depth_to_color(depth, -1.0, 2.0); }, {"depth_to_color"});
  expect_invalid_argument([&] { viz::depth_to_color(depth, 0.5, std::nan("")); }, {"depth_to_color"});
}

// ---- instance colours -------------------------------------------------------------------------------

TEST(InstanceColors, SameIdSameColorEverywhere) {
  cv::Mat ids(3, 3, CV_32SC1, cv::Scalar(7));
  ids.at<int32_t>(1, 1) = 8;
  ids.at<int32_t>(2, 2) = 7;
  const cv::Mat a = viz::instance_to_color(ids);
  const cv::Mat b = viz::instance_to_color(ids.clone());
  EXPECT_TRUE(images_equal(a, b));
  EXPECT_EQ(a.at<cv::Vec3b>(0, 0), a.at<cv::Vec3b>(2, 2));
  EXPECT_EQ(a.at<cv::Vec3b>(0, 0), viz::instance_color_bgr(7));
  EXPECT_EQ(a.at<cv::Vec3b>(1, 1), viz::instance_color_bgr(8));
  EXPECT_NE(a.at<cv::Vec3b>(0, 0), a.at<cv::Vec3b>(1, 1));
}

TEST(InstanceColors, IdZeroIsBlackAndNoOtherIdIs) {
  for (int cls : {viz::kUnknownClass, 0, 1, 2, 7}) {
    EXPECT_EQ(viz::instance_color_bgr(0, cls), cv::Vec3b(0, 0, 0));
    for (int32_t id : {1, 2, 3, 255, 65536, -1, std::numeric_limits<int32_t>::max()}) {
      EXPECT_NE(viz::instance_color_bgr(id, cls), cv::Vec3b(0, 0, 0)) << "id " << id << " class " << cls;
    }
  }
}

struct DistinctCase {
  int object_class;
  double min_pairwise;  // over ids 1..1000, all pairs
  double min_adjacent;  // over ids i, i + 1 (the leaves of one plant are numbered in a row)
};

class InstanceDistinct : public ::testing::TestWithParam<DistinctCase> {};

TEST_P(InstanceDistinct, ThousandIdsOfOneClassGetDistinctColors) {
  const DistinctCase c = GetParam();
  std::vector<cv::Vec3b> colors;
  for (int32_t id = 1; id <= 1000; ++id) colors.push_back(viz::instance_color_bgr(id, c.object_class));
  double min_pair = 1e9, min_adjacent = 1e9;
  for (std::size_t i = 0; i < colors.size(); ++i) {
    for (std::size_t j = i + 1; j < colors.size(); ++j) min_pair = std::min(min_pair, distance(colors[i], colors[j]));
    if (i + 1 < colors.size()) min_adjacent = std::min(min_adjacent, distance(colors[i], colors[i + 1]));
  }
  EXPECT_GE(min_pair, c.min_pairwise);
  EXPECT_GE(min_adjacent, c.min_adjacent);
}

// Soil is a few dark browns (a field has one soil instance); bright classes have room for more.
INSTANTIATE_TEST_SUITE_P(Classes, InstanceDistinct,
                         ::testing::Values(DistinctCase{0, 1.0, 20.0}, DistinctCase{1, 5.0, 40.0},
                                           DistinctCase{2, 5.0, 40.0},
                                           DistinctCase{viz::kUnknownClass, 5.0, 40.0}));

TEST(InstanceColors, ClassesGetTheirHueFamilies) {
  for (int32_t id = 1; id <= 500; ++id) {
    const cv::Vec3d soil = hsv_of(viz::instance_color_bgr(id, 0));
    const cv::Vec3d leaf = hsv_of(viz::instance_color_bgr(id, 1));
    const cv::Vec3d stalk = hsv_of(viz::instance_color_bgr(id, 2));
    const double tol = 3.0;  // degrees: 8-bit rounding of the colour and of OpenCV's hue
    EXPECT_LE(soil[2], 0.42 + 0.01) << "soil is dark, id " << id;
    EXPECT_GE(soil[0], 15.0 - tol);
    EXPECT_LE(soil[0], 45.0 + tol);
    EXPECT_GE(leaf[2], 0.55 - 0.01) << "leaves are bright, id " << id;
    EXPECT_GE(leaf[0], 50.0 - tol) << "leaves are yellow to green, id " << id;
    EXPECT_LE(leaf[0], 150.0 + tol);
    EXPECT_GE(stalk[2], 0.55 - 0.01) << "stalks are bright, id " << id;
    EXPECT_TRUE(stalk[0] <= 35.0 + tol || stalk[0] >= 340.0 - tol) << "stalks are red to orange, id " << id;
  }
}

TEST(InstanceColors, ClassImagePicksTheFamily) {
  cv::Mat ids(1, 3, CV_32SC1, cv::Scalar(42));
  cv::Mat classes(1, 3, CV_8UC1);
  classes.at<uint8_t>(0, 0) = 0, classes.at<uint8_t>(0, 1) = 1, classes.at<uint8_t>(0, 2) = 2;
  const cv::Mat color = viz::instance_to_color(ids, classes);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(color.at<cv::Vec3b>(0, c), viz::instance_color_bgr(42, c));
}

TEST(InstanceColors, BoundariesAreOnePixelOnTheUpperLeftSide) {
  cv::Mat ids(4, 6, CV_32SC1, cv::Scalar(1));
  ids.colRange(3, 6).setTo(cv::Scalar(2));
  const cv::Mat mask = viz::instance_boundaries(ids);
  ASSERT_EQ(mask.type(), CV_8UC1);
  for (int r = 0; r < ids.rows; ++r) {
    for (int c = 0; c < ids.cols; ++c) EXPECT_EQ(mask.at<uint8_t>(r, c), c == 2 ? 255 : 0) << r << "," << c;
  }
  viz::InstanceColorOptions options;
  options.boundaries = true;
  options.boundary_bgr = cv::Vec3b(1, 2, 3);
  const cv::Mat color = viz::instance_to_color(ids, cv::Mat(), options);
  EXPECT_EQ(color.at<cv::Vec3b>(0, 2), cv::Vec3b(1, 2, 3));
  EXPECT_EQ(color.at<cv::Vec3b>(0, 1), viz::instance_color_bgr(1));
  EXPECT_EQ(color.at<cv::Vec3b>(0, 3), viz::instance_color_bgr(2));
}

TEST(InstanceColors, WrongTypesThrowNamingFunctionAndType) {
  const cv::Mat u16(2, 2, CV_16UC1, cv::Scalar(1));
  expect_invalid_argument([&] { viz::instance_to_color(u16); }, {"instance_to_color", "CV_16UC1"});
  const cv::Mat ids(2, 2, CV_32SC1, cv::Scalar(1));
  const cv::Mat cls32(2, 2, CV_32SC1, cv::Scalar(1));
  expect_invalid_argument([&] { viz::instance_to_color(ids, cls32); }, {"instance_to_color", "CV_32SC1"});
  const cv::Mat cls_small(1, 2, CV_8UC1, cv::Scalar(1));
  expect_invalid_argument([&] { viz::instance_to_color(ids, cls_small); }, {"instance_to_color", "object_class"});
  expect_invalid_argument([&] { viz::instance_boundaries(u16); }, {"instance_boundaries", "CV_16UC1"});
}

// ---- bird's-eye view -------------------------------------------------------------------------------

class BevScale : public ::testing::TestWithParam<double> {};

TEST_P(BevScale, PointOneMetreAheadIsPpmPixelsAboveTheOrigin) {
  viz::BevOptions options;
  options.pixels_per_m = GetParam();
  const std::vector<float> x{1.0f, 0.0f}, y{0.0f, 1.0f}, z{1.0f, 0.5f};
  const cv::Mat img = viz::birds_eye_view(x, y, z, options);
  const cv::Point origin = viz::bev_pixel(options, 0.0, 0.0);
  const int ppm = static_cast<int>(options.pixels_per_m);
  EXPECT_EQ(origin, cv::Point(static_cast<int>(options.left_m * ppm), static_cast<int>(options.ahead_m * ppm)));
  EXPECT_EQ(img.at<cv::Vec3b>(origin), cv::Vec3b(255, 255, 255)) << "origin marker";
  const auto height_color = [&](double z_m) {
    return viz::colormap_bgr(options.colormap, (z_m - options.min_z_m) / (options.max_z_m - options.min_z_m));
  };
  EXPECT_EQ(viz::bev_pixel(options, 1.0, 0.0), origin + cv::Point(0, -ppm));
  EXPECT_EQ(img.at<cv::Vec3b>(origin + cv::Point(0, -ppm)), height_color(1.0)) << "1 m ahead: ppm rows up";
  EXPECT_EQ(viz::bev_pixel(options, 0.0, 1.0), origin + cv::Point(-ppm, 0));
  EXPECT_EQ(img.at<cv::Vec3b>(origin + cv::Point(-ppm, 0)), height_color(0.5)) << "1 m left: ppm columns left";
}

INSTANTIATE_TEST_SUITE_P(PixelsPerMetre, BevScale, ::testing::Values(20.0, 50.0, 100.0));

TEST(BirdsEye, SizeFollowsTheRanges) {
  viz::BevOptions options;
  options.ahead_m = 6.0, options.behind_m = 1.0, options.left_m = 2.0, options.right_m = 3.0;
  options.pixels_per_m = 40.0;
  EXPECT_EQ(viz::bev_size(options), cv::Size(200, 280));
  const cv::Mat img = viz::birds_eye_view(std::vector<Eigen::Vector3f>{}, options);
  EXPECT_EQ(img.size(), cv::Size(200, 280));
  EXPECT_EQ(img.type(), CV_8UC3);
}

TEST(BirdsEye, HighestPointOfAPixelWins) {
  viz::BevOptions options;
  options.point_radius_px = 0;
  const std::vector<float> x{2.0f, 2.0f, 2.0f}, y{1.0f, 1.0f, 1.0f}, z{0.3f, 1.8f, 0.9f};
  const cv::Mat img = viz::birds_eye_view(x, y, z, options);
  const double t = (1.8 - options.min_z_m) / (options.max_z_m - options.min_z_m);
  EXPECT_EQ(img.at<cv::Vec3b>(viz::bev_pixel(options, 2.0, 1.0)), viz::colormap_bgr(options.colormap, t));
}

TEST(BirdsEye, PointsOutOfRangeOrNotFiniteAreSkipped) {
  viz::BevOptions options;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> x{50.0f, -50.0f, 1.0f, nan, 1.0f}, y{0.0f, 0.0f, 40.0f, 0.0f, 1.0f},
      z{0.0f, 0.0f, 0.0f, 0.0f, nan};
  const cv::Mat empty_view = viz::birds_eye_view(std::vector<Eigen::Vector3f>{}, options);
  EXPECT_TRUE(images_equal(viz::birds_eye_view(x, y, z, options), empty_view));
}

TEST(BirdsEye, ColorByLabelUsesInstanceColors) {
  viz::BevOptions options;
  options.color_by = viz::BevColorBy::kLabel;
  const std::vector<Eigen::Vector3f> points{{2.0f, 0.0f, 0.5f}, {3.0f, -1.0f, 0.5f}, {4.0f, 1.0f, 0.5f}};
  const std::vector<uint32_t> labels{5, 6, 0};
  const std::vector<uint8_t> classes{1, 2, 0};
  viz::BevValues values;
  values.label = labels;
  values.object_class = classes;
  const cv::Mat img = viz::birds_eye_view(points, options, values);
  EXPECT_EQ(img.at<cv::Vec3b>(viz::bev_pixel(options, 2.0, 0.0)), viz::instance_color_bgr(5, 1));
  EXPECT_EQ(img.at<cv::Vec3b>(viz::bev_pixel(options, 3.0, -1.0)), viz::instance_color_bgr(6, 2));
  EXPECT_EQ(img.at<cv::Vec3b>(viz::bev_pixel(options, 4.0, 1.0)), cv::Vec3b(128, 128, 128)) << "label 0: grey";
}

TEST(BirdsEye, ColorByIntensityUsesTheColormap) {
  viz::BevOptions options;
  options.color_by = viz::BevColorBy::kIntensity;
  options.colormap = viz::Colormap::kViridis;
  const std::vector<float> x{2.0f}, y{0.0f}, z{0.0f}, intensity{255.0f};
  viz::BevValues values;
  values.intensity = intensity;
  const cv::Mat img = viz::birds_eye_view(x, y, z, options, values);
  EXPECT_EQ(img.at<cv::Vec3b>(viz::bev_pixel(options, 2.0, 0.0)), viz::colormap_bgr(viz::Colormap::kViridis, 1.0));
}

TEST(BirdsEye, EigenPointsDrawLikeSpans) {
  const std::vector<Eigen::Vector3f> points{{1.0f, 0.5f, 0.2f}, {4.0f, -2.0f, 1.5f}, {-1.0f, 3.0f, 0.0f}};
  std::vector<float> x, y, z;
  for (const auto& p : points) x.push_back(p.x()), y.push_back(p.y()), z.push_back(p.z());
  EXPECT_TRUE(images_equal(viz::birds_eye_view(points), viz::birds_eye_view(x, y, z)));
}

TEST(BirdsEye, BadInputsThrow) {
  const std::vector<float> two{1.0f, 2.0f}, three{1.0f, 2.0f, 3.0f};
  expect_invalid_argument([&] { viz::birds_eye_view(two, three, two); }, {"birds_eye_view", "x_m"});
  viz::BevOptions label_options;
  label_options.color_by = viz::BevColorBy::kLabel;
  expect_invalid_argument([&] { viz::birds_eye_view(two, two, two, label_options); }, {"birds_eye_view", "label"});
  viz::BevOptions bad;
  bad.pixels_per_m = 0.0;
  expect_invalid_argument([&] { viz::birds_eye_view(two, two, two, bad); }, {"birds_eye_view", "pixels_per_m"});
  bad = {};
  bad.pixels_per_m = 10000.0;
  expect_invalid_argument([&] { viz::birds_eye_view(two, two, two, bad); }, {"birds_eye_view", "8192"});
  bad = {};
  bad.left_m = -1.0;
  expect_invalid_argument([&] { viz::birds_eye_view(two, two, two, bad); }, {"birds_eye_view"});
}

// ---- overlays -------------------------------------------------------------------------------------

TEST(Overlay, BlendMaskMixesOnlyInsideTheMask) {
  cv::Mat img(2, 2, CV_8UC3, cv::Scalar(100, 100, 100));
  cv::Mat mask(2, 2, CV_8UC1, cv::Scalar(0));
  mask.at<uint8_t>(0, 0) = 255;
  mask.at<uint8_t>(1, 1) = 1;
  viz::blend_mask(img, mask, cv::Scalar(200, 0, 100), 0.5);
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), cv::Vec3b(150, 50, 100));
  EXPECT_EQ(img.at<cv::Vec3b>(1, 1), cv::Vec3b(150, 50, 100));
  EXPECT_EQ(img.at<cv::Vec3b>(0, 1), cv::Vec3b(100, 100, 100));
  viz::blend_mask(img, mask, cv::Scalar(1, 2, 3), 1.0);
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), cv::Vec3b(1, 2, 3));
}

TEST(Overlay, BlendImageSkipsBlackOverlayPixelsByDefault) {
  cv::Mat img(1, 2, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::Mat over(1, 2, CV_8UC3, cv::Scalar(0, 0, 0));
  over.at<cv::Vec3b>(0, 1) = cv::Vec3b(110, 120, 130);
  viz::blend_image(img, over, 1.0);
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(img.at<cv::Vec3b>(0, 1), cv::Vec3b(110, 120, 130));
}

TEST(Overlay, WrongTypesThrowNamingFunctionAndType) {
  cv::Mat gray(2, 2, CV_8UC1, cv::Scalar(0));
  const cv::Mat mask(2, 2, CV_8UC1, cv::Scalar(255));
  expect_invalid_argument([&] { viz::blend_mask(gray, mask, cv::Scalar(1, 1, 1), 0.5); }, {"blend_mask", "CV_8UC1"});
  cv::Mat img(2, 2, CV_8UC3, cv::Scalar(0, 0, 0));
  expect_invalid_argument([&] { viz::blend_mask(img, mask, cv::Scalar(1, 1, 1), 1.5); }, {"blend_mask", "alpha"});
  expect_invalid_argument([&] { viz::draw_text(gray, "x", {0, 0}); }, {"draw_text", "CV_8UC1"});
  expect_invalid_argument([&] { viz::draw_polygon(gray, {{0.f, 0.f}, {1.f, 1.f}}, cv::Scalar(1, 1, 1)); },
                          {"draw_polygon", "CV_8UC1"});
}

TEST(Overlay, TextBoxStaysInsideTheImageAndOnlyItChanges) {
  cv::Mat img(60, 200, CV_8UC3, cv::Scalar(200, 200, 200));
  const cv::Mat before = img.clone();
  const cv::Rect box = viz::draw_text(img, "leaf 12", {190, 55});  // would stick out: shifted in
  ASSERT_FALSE(box.empty());
  EXPECT_EQ(box & cv::Rect(0, 0, img.cols, img.rows), box);
  EXPECT_EQ(box.size(), viz::text_box_size("leaf 12"));
  cv::Mat diff;
  cv::absdiff(img, before, diff);
  cv::Mat outside = diff.clone();
  outside(box).setTo(cv::Scalar(0, 0, 0));
  EXPECT_EQ(cv::countNonZero(outside.reshape(1)), 0);
  EXPECT_GT(cv::countNonZero(diff(box).clone().reshape(1)), 0);
  EXPECT_TRUE(viz::draw_text(img, "", {0, 0}).empty());
}

TEST(Overlay, PolygonIsOutlinedFilledAndLabelled) {
  cv::Mat img(100, 100, CV_8UC3, cv::Scalar(0, 0, 0));
  const std::vector<cv::Point2f> square{{30.f, 40.f}, {70.f, 40.f}, {70.f, 80.f}, {30.f, 80.f}};
  viz::PolygonStyle style;
  style.fill_alpha = 1.0;
  style.label.box_alpha = 1.0;
  style.label.box_bgr = cv::Scalar(10, 10, 10);
  viz::draw_polygon(img, square, cv::Scalar(0, 255, 0), "stalk 3", style);
  EXPECT_EQ(img.at<cv::Vec3b>(60, 50), cv::Vec3b(0, 255, 0)) << "filled inside";
  EXPECT_EQ(img.at<cv::Vec3b>(40, 50), cv::Vec3b(0, 255, 0)) << "outline on the edge";
  EXPECT_EQ(img.at<cv::Vec3b>(90, 50), cv::Vec3b(0, 0, 0)) << "nothing outside";
  const cv::Size label = viz::text_box_size("stalk 3", style.label);
  EXPECT_EQ(img.at<cv::Vec3b>(40 - style.thickness_px - label.height + 1, 31), cv::Vec3b(10, 10, 10)) << "label above";
}

TEST(Tiles, SheetLaysOutRowsWithCaptions) {
  const cv::Mat a(40, 60, CV_8UC3, cv::Scalar(255, 0, 0));
  const cv::Mat b(20, 30, CV_8UC1, cv::Scalar(128));  // enlarged 2x to the cell width
  const cv::Mat c(30, 60, CV_8UC3, cv::Scalar(0, 0, 255));
  viz::TileOptions options;
  options.columns = 2;
  options.gap_px = 4;
  const cv::Mat sheet = viz::tile_images({{a, "colour"}, {b, "grey"}, {c, ""}}, options);
  const int caption_h = viz::text_box_size("Ag", options.caption).height;
  EXPECT_EQ(sheet.cols, 4 + 2 * (60 + 4));
  EXPECT_EQ(sheet.rows, 4 + (40 + caption_h) + 4 + (30 + caption_h) + 4);
  EXPECT_EQ(sheet.at<cv::Vec3b>(4 + 20, 4 + 30), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(sheet.at<cv::Vec3b>(4 + 39, 4 + 64 + 59), cv::Vec3b(128, 128, 128));
  EXPECT_EQ(sheet.at<cv::Vec3b>(4 + 40 + caption_h + 4 + 10, 4 + 10), cv::Vec3b(0, 0, 255));
  EXPECT_TRUE(viz::tile_images({}).empty());
  const cv::Mat f(4, 4, CV_32FC1, cv::Scalar(0));
  expect_invalid_argument([&] { viz::tile_images({{a, ""}, {f, ""}}); }, {"tile_images", "tile 1", "CV_32FC1"});
}

// ---- channel order and PNG files ---------------------------------------------------------------------

TEST(Channels, ToBgrReordersRgb) {
  const cv::Mat rgb(1, 1, CV_8UC3, cv::Scalar(10, 20, 30));  // R 10, G 20, B 30
  EXPECT_EQ(viz::to_bgr(rgb, viz::ChannelOrder::kRgb).at<cv::Vec3b>(0, 0), cv::Vec3b(30, 20, 10));
  EXPECT_EQ(viz::to_bgr(rgb, viz::ChannelOrder::kBgr).at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
  const cv::Mat gray(1, 1, CV_8UC1, cv::Scalar(7));
  EXPECT_EQ(viz::to_bgr(gray, viz::ChannelOrder::kRgb).at<cv::Vec3b>(0, 0), cv::Vec3b(7, 7, 7));
  expect_invalid_argument([] { viz::to_bgr(cv::Mat(1, 1, CV_16UC1), viz::ChannelOrder::kBgr); },
                          {"to_bgr", "CV_16UC1"});
}

TEST(Png, BgrRoundTripIsExact) {
  ScratchDir dir;
  cv::Mat img(13, 17, CV_8UC3);
  cv::randu(img, 0, 256);  // cv::theRNG() starts from a fixed seed
  const std::string path = (dir.path / "bgr.png").string();
  viz::write_png(path, img);
  EXPECT_TRUE(images_equal(cv::imread(path, cv::IMREAD_UNCHANGED), img));
}

TEST(Png, RgbInputIsWrittenInTrueColours) {
  ScratchDir dir;
  const cv::Mat rgb(2, 3, CV_8UC3, cv::Scalar(250, 10, 20));  // R 250: red
  const std::string path = (dir.path / "rgb.png").string();
  viz::write_png(path, rgb, viz::ChannelOrder::kRgb);
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);  // OpenCV reads B, G, R
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(back.at<cv::Vec3b>(1, 2), cv::Vec3b(20, 10, 250));
}

TEST(Png, SixteenBitGreyRoundTripIsExact) {
  ScratchDir dir;
  cv::Mat depth(5, 7, CV_16UC1);
  for (int i = 0; i < depth.rows * depth.cols; ++i) depth.at<uint16_t>(i / 7, i % 7) = static_cast<uint16_t>(i * 1777);
  const std::string path = (dir.path / "depth.png").string();
  viz::write_png(path, depth);
  EXPECT_TRUE(images_equal(cv::imread(path, cv::IMREAD_UNCHANGED), depth));
}

TEST(Png, UnwritablePathThrowsRuntimeErrorNamingThePath) {
  const std::string path = "/nonexistent_dir_cornfusion/sub/out.png";
  try {
    viz::write_png(path, cv::Mat(2, 2, CV_8UC3, cv::Scalar(1, 2, 3)));
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    ADD_FAILURE() << "invalid_argument instead of runtime_error: " << e.what();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(Png, WrongTypeOrEmptyThrowsInvalidArgument) {
  expect_invalid_argument([] { viz::write_png("/tmp/x.png", cv::Mat(2, 2, CV_32FC1, cv::Scalar(0))); },
                          {"write_png", "CV_32FC1"});
  expect_invalid_argument([] { viz::write_png("/tmp/x.png", cv::Mat()); }, {"write_png", "empty"});
}

// ---- the whole set, for a person to look at ------------------------------------------------------------

TEST(ContactSheet, SyntheticViewsMakeOnePicture) {
  // A synthetic frame: soil below, two "stalks" and "leaves" as rectangles, depth rising upwards.
  const int w = 160, h = 120;
  cv::Mat rgb(h, w, CV_8UC3, cv::Scalar(110, 90, 60));  // R, G, B: brown soil
  cv::Mat depth(h, w, CV_16UC1), ids(h, w, CV_32SC1, cv::Scalar(1)), cls(h, w, CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < h; ++r) depth.row(r).setTo(cv::Scalar(4000 - 25 * r));
  depth(cv::Rect(0, 0, w, 10)).setTo(cv::Scalar(0));  // sky: invalid
  for (int p = 0; p < 2; ++p) {
    const cv::Rect stalk(40 + 70 * p, 20, 8, 90);
    ids(stalk).setTo(cv::Scalar(2 + 10 * p));
    cls(stalk).setTo(cv::Scalar(2));
    rgb(stalk).setTo(cv::Scalar(150, 170, 90));
    for (int l = 0; l < 3; ++l) {
      const cv::Rect leaf(stalk.x + (l % 2 == 0 ? 8 : -28), 30 + 22 * l, 28, 10);
      ids(leaf).setTo(cv::Scalar(3 + 10 * p + l));
      cls(leaf).setTo(cv::Scalar(1));
      rgb(leaf).setTo(cv::Scalar(60, 150, 40));
    }
  }
  const cv::Mat color = viz::to_bgr(rgb, viz::ChannelOrder::kRgb);
  viz::DepthColorOptions depth_options;
  depth_options.legend = true;
  const cv::Mat depth_color = viz::depth_to_color(depth, 0.5, 4.0, depth_options);
  viz::InstanceColorOptions inst_options;
  inst_options.boundaries = true;
  const cv::Mat inst = viz::instance_to_color(ids, cls, inst_options);
  cv::Mat overlay = color.clone();
  viz::blend_image(overlay, viz::instance_to_color(ids, cls), 0.5);
  viz::draw_polygon(overlay, {{38.f, 18.f}, {50.f, 18.f}, {50.f, 112.f}, {38.f, 112.f}}, cv::Scalar(0, 128, 255),
                    "stalk 2");
  std::vector<Eigen::Vector3f> cloud;
  for (int i = 0; i < 720; ++i) {
    const double a = i * 3.14159265358979 / 360.0;
    cloud.emplace_back(static_cast<float>(4.0 * std::cos(a)), static_cast<float>(4.0 * std::sin(a)),
                       static_cast<float>(0.2 + 0.3 * std::sin(3.0 * a)));
    cloud.emplace_back(static_cast<float>(1.0 + 0.1 * (i % 60)), static_cast<float>(0.75 * ((i / 60) % 3) - 0.75),
                       static_cast<float>(0.03 * (i % 60)));
  }
  viz::BevOptions bev_options;
  bev_options.ahead_m = 6.0, bev_options.behind_m = 1.0, bev_options.left_m = 3.0, bev_options.right_m = 3.0;
  bev_options.pixels_per_m = 40.0;
  const cv::Mat bev = viz::birds_eye_view(cloud, bev_options);
  viz::TileOptions tile_options;
  tile_options.cell_width_px = 320;
  const cv::Mat sheet = viz::tile_images({{color, "colour (rgb8)"},
                                          {depth_color, "depth 0.5-4 m, TURBO"},
                                          {inst, "instances by class"},
                                          {overlay, "overlay + polygon"},
                                          {bev, "LiDAR bird's-eye, by height"}},
                                         tile_options);
  ASSERT_FALSE(sheet.empty());
  const fs::path out_dir = fs::path(CORNFUSION_BINARY_DIR) / "test" / "viz";
  fs::create_directories(out_dir);
  const std::string path = (out_dir / "viz_contact_sheet.png").string();
  viz::write_png(path, sheet);
  EXPECT_EQ(cv::imread(path, cv::IMREAD_COLOR).size(), sheet.size());
}
