// CameraInfo <-> intrinsics: a D435-like camera round-trips; unusable calibrations are rejected.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cornfusion/common/camera_info.hpp"

namespace cornfusion::common {
namespace {

CameraIntrinsics d435_colour() {
  CameraIntrinsics in;
  in.width = 640;
  in.height = 480;
  in.fx_px = 615.2;
  in.fy_px = 615.8;
  in.cx_px = 322.1;
  in.cy_px = 238.9;
  in.distortion_model = "plumb_bob";
  in.distortion = {0.0, 0.0, 0.0, 0.0, 0.0};
  return in;
}

void expect_bad(const sensor_msgs::msg::CameraInfo& msg, const char* why) {
  try {
    (void)intrinsics_from_camera_info(msg);
    ADD_FAILURE() << "accepted: " << why;
  } catch (const MessageError& e) {
    EXPECT_EQ(e.code(), MessageErrorCode::kBadIntrinsics) << why;
  }
}

TEST(CameraInfo, RoundTrip) {
  const auto msg = to_camera_info(d435_colour(), std_msgs::msg::Header());
  const CameraIntrinsics back = intrinsics_from_camera_info(msg);
  EXPECT_EQ(back.width, 640u);
  EXPECT_DOUBLE_EQ(back.fx_px, 615.2);
  EXPECT_DOUBLE_EQ(back.cy_px, 238.9);
  EXPECT_EQ(back.distortion_model, "plumb_bob");
  EXPECT_FALSE(back.has_distortion());
  EXPECT_DOUBLE_EQ(back.K()(0, 2), 322.1);
  EXPECT_DOUBLE_EQ(msg.p()[0], 615.2);
  EXPECT_DOUBLE_EQ(msg.r()[4], 1.0);
}

TEST(CameraInfoMalformed, ZeroFocalLength) {
  auto msg = to_camera_info(d435_colour(), std_msgs::msg::Header());
  msg.k()[0] = 0.0;
  expect_bad(msg, "fx = 0");
  msg.k()[0] = -615.0;
  expect_bad(msg, "fx < 0");
}

TEST(CameraInfoMalformed, NonFiniteK) {
  auto msg = to_camera_info(d435_colour(), std_msgs::msg::Header());
  msg.k()[4] = std::numeric_limits<double>::quiet_NaN();
  expect_bad(msg, "fy NaN");
}

TEST(CameraInfoMalformed, ZeroSizeAndPrincipalPointOutside) {
  auto msg = to_camera_info(d435_colour(), std_msgs::msg::Header());
  msg.width(0);
  expect_bad(msg, "width 0");
  msg = to_camera_info(d435_colour(), std_msgs::msg::Header());
  msg.k()[2] = 700.0;
  expect_bad(msg, "cx outside");
}

TEST(CameraInfoMalformed, BadLastRow) {
  auto msg = to_camera_info(d435_colour(), std_msgs::msg::Header());
  msg.k()[8] = 0.0;
  expect_bad(msg, "K(2,2) = 0 (an all-zero, uncalibrated CameraInfo)");
}

TEST(CameraInfoMalformed, DistortionModelAndCount) {
  auto msg = to_camera_info(d435_colour(), std_msgs::msg::Header());
  msg.distortion_model("fisheye_magic");
  expect_bad(msg, "unknown model");
  msg.distortion_model("plumb_bob");
  msg.d({0.1, 0.2});
  expect_bad(msg, "plumb_bob with 2 coefficients");
  msg.distortion_model("");
  msg.d({0.1});
  expect_bad(msg, "coefficients without model");
  msg.distortion_model("rational_polynomial");
  msg.d(std::vector<double>(8, 0.01));
  EXPECT_NO_THROW((void)intrinsics_from_camera_info(msg));
  msg.d()[3] = std::numeric_limits<double>::infinity();
  expect_bad(msg, "Inf coefficient");
}

TEST(CameraInfoMalformed, BinningAndRoiAreRejectedNotIgnored) {
  auto msg = to_camera_info(d435_colour(), std_msgs::msg::Header());
  msg.binning_x(2);
  expect_bad(msg, "binning");
  msg = to_camera_info(d435_colour(), std_msgs::msg::Header());
  msg.roi().width(100);
  msg.roi().height(100);
  expect_bad(msg, "roi");
}

TEST(CameraInfoMalformed, DefaultConstructedIsRejected) {
  expect_bad(sensor_msgs::msg::CameraInfo(), "all zero");
}

}  // namespace
}  // namespace cornfusion::common
