// Calibration files (cornfusion/calibration/calibration_files.hpp): the shipped files match the simulator's
// rig and camera, round trips, and every malformed file is refused with its line and column.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "cornfusion/calibration/calibration_files.hpp"
#include "cornfusion/sim/camera.hpp"
#include "cornfusion/sim/rig.hpp"

namespace {

using cornfusion::calibration::CalibrationError;
using cornfusion::calibration::read_camera_info_yaml;
using cornfusion::calibration::read_extrinsics_yaml;

const std::string kSource = CORNFUSION_SOURCE_DIR;

/// Writes `text` into a fresh temporary file and returns its path.
std::string temp_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "cornfusion_calibration_test";
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

const std::string kGoodCamera =
    "image_width: 640\n"
    "image_height: 480\n"
    "camera_name: cam\n"
    "camera_matrix:\n"
    "  rows: 3\n"
    "  cols: 3\n"
    "  data: [500, 0, 320, 0, 510, 240, 0, 0, 1]\n"
    "distortion_model: plumb_bob\n"
    "distortion_coefficients:\n"
    "  rows: 1\n"
    "  cols: 5\n"
    "  data: [0.1, -0.2, 0.001, 0.002, 0.03]\n"
    "rectification_matrix:\n"
    "  rows: 3\n"
    "  cols: 3\n"
    "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
    "projection_matrix:\n"
    "  rows: 3\n"
    "  cols: 4\n"
    "  data: [500, 0, 320, 0, 0, 510, 240, 0, 0, 0, 1, 0]\n";

/// The error for `text` (with `from` replaced by `to`), which must be a CalibrationError.
CalibrationError camera_error(const std::string& from, const std::string& to) {
  std::string text = kGoodCamera;
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  try {
    read_camera_info_yaml(temp_file("camera.yaml", text));
  } catch (const CalibrationError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for " << to;
  return CalibrationError("", 0, 0, "");
}

TEST(CameraInfoYaml, ShippedFileIsTheSimulatorsCamera) {
  const auto c = read_camera_info_yaml(kSource + "/config/calibration/d435_color_640x480.yaml");
  const auto k = cornfusion::sim::pinhole_from_fov(640, 480, 69.4, 42.5);  // config/rig.yaml's camera
  EXPECT_EQ(c.camera_name, "d435_color");
  EXPECT_EQ(c.intrinsics.width, 640u);
  EXPECT_EQ(c.intrinsics.height, 480u);
  EXPECT_NEAR(c.intrinsics.fx_px, k.fx_px, 1e-9);
  EXPECT_NEAR(c.intrinsics.fy_px, k.fy_px, 1e-9);
  EXPECT_NEAR(c.intrinsics.cx_px, k.cx_px, 1e-12);
  EXPECT_NEAR(c.intrinsics.cy_px, k.cy_px, 1e-12);
  EXPECT_FALSE(c.intrinsics.has_distortion());
}

TEST(CameraInfoYaml, RoundTrips) {
  const auto a = read_camera_info_yaml(temp_file("good.yaml", kGoodCamera));
  EXPECT_EQ(a.intrinsics.distortion_model, "plumb_bob");
  ASSERT_EQ(a.intrinsics.distortion.size(), 5u);
  EXPECT_DOUBLE_EQ(a.intrinsics.distortion[4], 0.03);
  EXPECT_DOUBLE_EQ(a.projection(1, 1), 510.0);
  const auto b = read_camera_info_yaml(temp_file("again.yaml", cornfusion::calibration::camera_info_yaml(a)));
  EXPECT_EQ(b.camera_name, a.camera_name);
  EXPECT_EQ(b.intrinsics.K(), a.intrinsics.K());
  EXPECT_EQ(b.intrinsics.distortion, a.intrinsics.distortion);
  EXPECT_EQ(b.projection, a.projection);
}

TEST(CameraInfoYaml, RefusesMalformedFilesAtTheirPlace) {
  // A negative focal length: reported at camera_matrix.data (line 7, column 9).
  auto e = camera_error("data: [500, 0, 320", "data: [-500, 0, 320");
  EXPECT_EQ(e.line(), 7);
  EXPECT_EQ(e.column(), 9);
  EXPECT_NE(std::string(e.what()).find("fx (data[0]) must be > 0"), std::string::npos) << e.what();
  e = camera_error("cols: 3\n  data: [500", "cols: 4\n  data: [500");
  EXPECT_EQ(e.line(), 5);  // the camera_matrix mapping
  EXPECT_NE(std::string(e.what()).find("must be 3x3"), std::string::npos) << e.what();
  e = camera_error("  data: [0.1, -0.2, 0.001, 0.002, 0.03]", "  data: [0.1, -0.2]");
  EXPECT_EQ(e.line(), 12);
  EXPECT_NE(std::string(e.what()).find("2 numbers, rows x cols = 5"), std::string::npos) << e.what();
  e = camera_error("image_height: 480\n", "image_height: 480\nfocal: 3\n");
  EXPECT_EQ(e.line(), 3);
  EXPECT_NE(std::string(e.what()).find("unknown key 'focal'"), std::string::npos) << e.what();
  e = camera_error("distortion_model: plumb_bob", "distortion_model: fisheye");
  EXPECT_EQ(e.line(), 8);
  e = camera_error("data: [1, 0, 0, 0, 1, 0, 0, 0, 1]", "data: [1, 0, 0, 0, 2, 0, 0, 0, 1]");
  EXPECT_EQ(e.line(), 16);
  EXPECT_NE(std::string(e.what()).find("not a rotation"), std::string::npos) << e.what();
  e = camera_error("0, 510, 240, 0, 0, 1]", "0, 510, 4000, 0, 0, 1]");
  EXPECT_NE(std::string(e.what()).find("outside the 640x480 image"), std::string::npos) << e.what();
  e = camera_error("image_width: 640", "image_width: many");
  EXPECT_EQ(e.line(), 1);
  EXPECT_EQ(e.column(), 14);
  e = camera_error("camera_name: cam\n", "camera_name: [cam\n");  // YAML syntax
  EXPECT_GT(e.line(), 0);
  e = camera_error("projection_matrix:\n  rows: 3\n  cols: 4\n  data: [500, 0, 320, 0, 0, 510, 240, 0, 0, 0, 1, 0]\n", "");
  EXPECT_NE(std::string(e.what()).find("missing key 'projection_matrix'"), std::string::npos) << e.what();
  EXPECT_THROW(read_camera_info_yaml("/nonexistent/cornfusion/camera.yaml"), CalibrationError);
}

TEST(ExtrinsicsYaml, ShippedFileIsTheSimulatorsRig) {
  const auto t = read_extrinsics_yaml(kSource + "/config/calibration/rig_extrinsics.yaml");
  const auto x = cornfusion::sim::make_extrinsics(cornfusion::sim::RigParams{});  // = config/rig.yaml's values
  ASSERT_EQ(t.size(), 3u);
  const Eigen::Isometry3d expected[3] = {x.T_base_lidar, x.T_base_camera_optical, x.T_base_imu};
  const char* children[3] = {cornfusion::sim::kLidarFrame, cornfusion::sim::kCameraColorOpticalFrame,
                             cornfusion::sim::kImuFrame};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(t[static_cast<std::size_t>(i)].parent, cornfusion::sim::kBaseFrame);
    EXPECT_EQ(t[static_cast<std::size_t>(i)].child, children[i]);
    EXPECT_TRUE(t[static_cast<std::size_t>(i)].T_parent_child.isApprox(expected[i], 1e-12)) << children[i];
  }
}

TEST(ExtrinsicsYaml, RoundTripsAndAcceptsRotationMatrices) {
  const std::string text =
      "transforms:\n"
      "  - parent: a\n"
      "    child: b\n"
      "    translation: [1, 2, 3]\n"
      "    rotation_matrix: [0, -1, 0, 1, 0, 0, 0, 0, 1]\n";
  const auto t = read_extrinsics_yaml(temp_file("m.yaml", text));
  ASSERT_EQ(t.size(), 1u);
  EXPECT_TRUE(t[0].T_parent_child.linear().isApprox(
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix(), 1e-15));
  const auto u = read_extrinsics_yaml(temp_file("m2.yaml", cornfusion::calibration::extrinsics_yaml(t)));
  EXPECT_TRUE(u[0].T_parent_child.isApprox(t[0].T_parent_child, 1e-15));
}

struct BadExtrinsics {
  const char* name;
  const char* text;
  int line;
  const char* says;
};

class ExtrinsicsErrors : public ::testing::TestWithParam<BadExtrinsics> {};

TEST_P(ExtrinsicsErrors, NameTheLine) {
  const BadExtrinsics& b = GetParam();
  try {
    read_extrinsics_yaml(temp_file(std::string(b.name) + ".yaml", b.text));
    FAIL() << "no error";
  } catch (const CalibrationError& e) {
    EXPECT_EQ(e.line(), b.line) << e.what();
    EXPECT_NE(std::string(e.what()).find(b.says), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Calibration, ExtrinsicsErrors,
    ::testing::Values(
        BadExtrinsics{"non_unit_quaternion",
                      "transforms:\n  - parent: a\n    child: b\n    translation: [0, 0, 0]\n    rotation: [0, 0, 0, 2]\n",
                      5, "not a unit quaternion"},
        BadExtrinsics{"non_orthonormal",
                      "transforms:\n  - parent: a\n    child: b\n    translation: [0, 0, 0]\n"
                      "    rotation_matrix: [1, 0.1, 0, 0, 1, 0, 0, 0, 1]\n",
                      5, "not orthonormal"},
        BadExtrinsics{"reflection",
                      "transforms:\n  - parent: a\n    child: b\n    translation: [0, 0, 0]\n"
                      "    rotation_matrix: [-1, 0, 0, 0, 1, 0, 0, 0, 1]\n",
                      5, "det +1"},
        BadExtrinsics{"both_rotations",
                      "transforms:\n  - parent: a\n    child: b\n    translation: [0, 0, 0]\n    rotation: [0, 0, 0, 1]\n"
                      "    rotation_matrix: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n",
                      2, "exactly one of"},
        BadExtrinsics{"short_translation",
                      "transforms:\n  - parent: a\n    child: b\n    translation: [0, 0]\n    rotation: [0, 0, 0, 1]\n", 4,
                      "3 numbers"},
        BadExtrinsics{"nan",
                      "transforms:\n  - parent: a\n    child: b\n    translation: [0, .nan, 0]\n    rotation: [0, 0, 0, 1]\n",
                      4, "finite"},
        BadExtrinsics{"self", "transforms:\n  - parent: a\n    child: a\n    translation: [0, 0, 0]\n    rotation: [0, 0, 0, 1]\n",
                      3, "both 'a'"},
        BadExtrinsics{"twice",
                      "transforms:\n  - parent: a\n    child: b\n    translation: [0, 0, 0]\n    rotation: [0, 0, 0, 1]\n"
                      "  - parent: a\n    child: b\n    translation: [0, 0, 0]\n    rotation: [0, 0, 0, 1]\n",
                      6, "given twice"},
        BadExtrinsics{"unknown_key",
                      "transforms:\n  - parent: a\n    child: b\n    translation: [0, 0, 0]\n    rotation: [0, 0, 0, 1]\n"
                      "    scale: 2\n",
                      6, "unknown key 'scale'"},
        BadExtrinsics{"empty", "transforms: []\n", 1, "non-empty list"}),
    [](const ::testing::TestParamInfo<BadExtrinsics>& i) { return std::string(i.param.name); });

}  // namespace
