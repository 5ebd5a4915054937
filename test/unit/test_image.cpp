// Image <-> cv::Mat: supported encodings, zero-copy view, every malformed case rejected with its code.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "cornfusion/common/image.hpp"

namespace cornfusion::common {
namespace {

MessageErrorCode code_of(const sensor_msgs::msg::Image& msg) {
  try {
    (void)to_mat(msg);
  } catch (const MessageError& e) {
    return e.code();
  }
  ADD_FAILURE() << "expected a MessageError";
  return MessageErrorCode::kBadIntrinsics;
}

struct EncodingCase {
  const char* encoding;
  int cv_type;
};

void PrintTo(const EncodingCase& c, std::ostream* os) { *os << c.encoding; }

class ImageEncodings : public ::testing::TestWithParam<EncodingCase> {};

TEST_P(ImageEncodings, RoundTripsAndViewsWithoutCopy) {
  const auto [encoding, type] = GetParam();
  cv::Mat mat(7, 5, type);
  cv::randu(mat, 0, 200);
  const auto msg = from_mat(mat, encoding, std_msgs::msg::Header());
  EXPECT_EQ(msg.encoding(), encoding);
  EXPECT_EQ(msg.step(), 5 * mat.elemSize());
  const cv::Mat view = to_mat(msg);
  EXPECT_EQ(view.data, msg.data().data()) << "to_mat must alias the message's buffer";
  EXPECT_EQ(view.type(), type);
  EXPECT_EQ(cv::norm(view, mat, cv::NORM_INF), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Supported, ImageEncodings,
                         ::testing::Values(EncodingCase{"rgb8", CV_8UC3}, EncodingCase{"bgr8", CV_8UC3},
                                           EncodingCase{"mono8", CV_8UC1}, EncodingCase{"16UC1", CV_16UC1},
                                           EncodingCase{"32FC1", CV_32FC1}),
                         [](const auto& p) { return std::string("enc_") + p.param.encoding; });

sensor_msgs::msg::Image depth_image() {
  return from_mat(cv::Mat(4, 6, CV_16UC1, cv::Scalar(1500)), "16UC1", std_msgs::msg::Header());
}

TEST(ImageMalformed, UnsupportedEncodingNamesTheSupportedOnes) {
  auto msg = depth_image();
  msg.encoding("yuv422");
  EXPECT_EQ(code_of(msg), MessageErrorCode::kUnsupportedEncoding);
  try {
    (void)to_mat(msg);
  } catch (const MessageError& e) {
    EXPECT_NE(std::string(e.what()).find("rgb8, bgr8, mono8, 16UC1, 32FC1"), std::string::npos) << e.what();
  }
}

TEST(ImageMalformed, ZeroSize) {
  auto msg = depth_image();
  msg.width(0);
  EXPECT_EQ(code_of(msg), MessageErrorCode::kZeroSize);
}

TEST(ImageMalformed, TruncatedData) {
  auto msg = depth_image();
  msg.data().resize(msg.data().size() - 2);
  EXPECT_EQ(code_of(msg), MessageErrorCode::kTruncatedData);
}

TEST(ImageMalformed, StepTooSmallOrMisaligned) {
  auto msg = depth_image();
  msg.step(11);  // < 6 * 2
  EXPECT_EQ(code_of(msg), MessageErrorCode::kInconsistentStep);
  msg = depth_image();
  msg.step(13);  // not a multiple of 2
  msg.data().resize(13 * 4);
  EXPECT_EQ(code_of(msg), MessageErrorCode::kInconsistentStep);
}

TEST(ImageMalformed, BigEndianMultiByte) {
  auto msg = depth_image();
  msg.is_bigendian(1);
  EXPECT_EQ(code_of(msg), MessageErrorCode::kBigEndian);
  // One byte per element: endianness does not matter.
  auto mono = from_mat(cv::Mat(2, 2, CV_8UC1, cv::Scalar(3)), "mono8", std_msgs::msg::Header());
  mono.is_bigendian(1);
  EXPECT_NO_THROW((void)to_mat(mono));
}

TEST(ImageMalformed, PaddedRowsAreViewedWithTheirStep) {
  auto msg = depth_image();
  std::vector<uint8_t> padded;
  for (int r = 0; r < 4; ++r) {
    padded.insert(padded.end(), msg.data().begin() + r * 12, msg.data().begin() + (r + 1) * 12);
    padded.insert(padded.end(), 4, 0xFF);
  }
  msg.step(16);
  msg.data(padded);
  const cv::Mat view = to_mat(msg);
  EXPECT_EQ(view.step[0], 16u);
  EXPECT_EQ(view.at<uint16_t>(3, 5), 1500);
}

TEST(ImageFromMat, RejectsTypeMismatchAndEmpty) {
  EXPECT_THROW(from_mat(cv::Mat(2, 2, CV_8UC1), "rgb8", std_msgs::msg::Header()), MessageError);
  EXPECT_THROW(from_mat(cv::Mat(), "mono8", std_msgs::msg::Header()), MessageError);
  EXPECT_THROW(from_mat(cv::Mat(2, 2, CV_8UC1), "jpeg", std_msgs::msg::Header()), MessageError);
}

TEST(ImageFromMat, CopiesNonContinuousMats) {
  cv::Mat big(10, 10, CV_8UC1);
  cv::randu(big, 0, 255);
  const cv::Mat roi = big(cv::Rect(2, 3, 4, 5));
  ASSERT_FALSE(roi.isContinuous());
  const auto msg = from_mat(roi, "mono8", std_msgs::msg::Header());
  EXPECT_EQ(msg.step(), 4u);
  EXPECT_EQ(cv::norm(to_mat(msg), roi, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace cornfusion::common
