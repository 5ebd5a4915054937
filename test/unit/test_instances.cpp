// cornfusion/common/instances.hpp: InstanceArray <-> InstanceSet, and the malformed messages it refuses.
#include <gtest/gtest.h>

#include <limits>

#include <opencv2/core.hpp>

#include "cornfusion/common/instances.hpp"

namespace {

using cornfusion::common::Instance;
using cornfusion::common::InstanceSet;
using cornfusion::common::MessageError;
using cornfusion::common::MessageErrorCode;
using cornfusion::common::ObjectClass;

InstanceSet sample_set() {
  InstanceSet set;
  set.image_width = 64;
  set.image_height = 48;
  set.source = "test";
  Instance leaf;
  leaf.id = 7;
  leaf.object_class = ObjectClass::kLeaf;
  leaf.score = 0.75f;
  leaf.box = cv::Rect(10, 5, 4, 3);
  leaf.contours = {{{10.f, 5.f}, {13.5f, 5.f}, {13.5f, 7.25f}}, {{1.f, 1.f}, {2.f, 1.f}, {2.f, 2.f}, {1.f, 2.f}}};
  leaf.fragment_ids = {3, 4};
  leaf.mask = cv::Mat::zeros(3, 4, CV_8UC1);
  leaf.mask.at<uint8_t>(1, 2) = 255;
  Instance stalk;
  stalk.id = 8;
  stalk.object_class = ObjectClass::kStalk;
  stalk.score = 1.0f;
  stalk.box = cv::Rect(0, 0, 64, 48);
  stalk.contours = {{{0.f, 0.f}, {63.f, 0.f}, {63.f, 47.f}}};
  set.instances = {leaf, stalk};
  return set;
}

std_msgs::msg::Header header() {
  std_msgs::msg::Header h;
  h.frame_id("camera_color_optical_frame");
  h.stamp().sec(12);
  return h;
}

MessageErrorCode code_of(const corn_msgs::msg::InstanceArray& msg) {
  try {
    cornfusion::common::from_msg(msg);
  } catch (const MessageError& e) {
    return e.code();
  }
  ADD_FAILURE() << "no MessageError";
  return MessageErrorCode::kZeroSize;
}

TEST(Instances, RoundTripKeepsEveryField) {
  const InstanceSet in = sample_set();
  const auto msg = cornfusion::common::to_msg(in, header());
  EXPECT_EQ(msg.header().frame_id(), "camera_color_optical_frame");
  EXPECT_EQ(msg.instances().at(0).mask().encoding(), "mono8");
  EXPECT_TRUE(msg.instances().at(1).mask().data().empty());
  const InstanceSet out = cornfusion::common::from_msg(msg);
  EXPECT_EQ(out.image_width, 64);
  EXPECT_EQ(out.image_height, 48);
  EXPECT_EQ(out.source, "test");
  ASSERT_EQ(out.instances.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const Instance& a = in.instances[i];
    const Instance& b = out.instances[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.object_class, b.object_class);
    EXPECT_EQ(a.score, b.score);
    EXPECT_EQ(a.box, b.box);
    EXPECT_EQ(a.contours, b.contours);
    EXPECT_EQ(a.fragment_ids, b.fragment_ids);
    EXPECT_EQ(a.mask.empty(), b.mask.empty());
    if (!a.mask.empty()) {
      EXPECT_EQ(cv::countNonZero(a.mask != b.mask), 0);
    }
  }
  EXPECT_STREQ(cornfusion::common::to_string(ObjectClass::kStalk), "stalk");
}

TEST(Instances, RefusesMalformedMessages) {
  const auto good = cornfusion::common::to_msg(sample_set(), header());
  auto m = good;
  m.image_width(0);
  EXPECT_EQ(code_of(m), MessageErrorCode::kZeroSize);
  m = good;
  m.instances()[0].object_class(9);
  EXPECT_EQ(code_of(m), MessageErrorCode::kBadField);
  m = good;
  m.instances()[1].box().width(65);  // beyond the 64-pixel image
  EXPECT_EQ(code_of(m), MessageErrorCode::kBadField);
  m = good;
  m.instances()[1].box().x_offset(std::numeric_limits<uint32_t>::max());  // no overflow to "inside"
  EXPECT_EQ(code_of(m), MessageErrorCode::kBadField);
  m = good;
  m.instances()[0].contours()[0].points().resize(2);
  EXPECT_EQ(code_of(m), MessageErrorCode::kBadField);
  m = good;
  m.instances()[0].contours()[0].points()[1].x(std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(code_of(m), MessageErrorCode::kBadField);
  m = good;
  m.instances()[0].score(std::numeric_limits<float>::infinity());
  EXPECT_EQ(code_of(m), MessageErrorCode::kBadField);
  m = good;
  m.instances()[0].mask().encoding("rgb8");
  EXPECT_EQ(code_of(m), MessageErrorCode::kUnsupportedEncoding);
  m = good;
  m.instances()[0].mask().width(3);  // 3x3 mask for a 4x3 box
  m.instances()[0].mask().step(3);
  EXPECT_EQ(code_of(m), MessageErrorCode::kBadField);
  m = good;
  m.instances()[0].mask().data().resize(5);
  EXPECT_EQ(code_of(m), MessageErrorCode::kTruncatedData);
}

TEST(Instances, ToMsgRefusesAMaskOfTheWrongSize) {
  InstanceSet set = sample_set();
  set.instances[0].mask = cv::Mat::zeros(2, 2, CV_8UC1);
  EXPECT_THROW(cornfusion::common::to_msg(set, header()), MessageError);
}

}  // namespace
