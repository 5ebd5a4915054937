// PointCloud2 helpers: layouts accepted, every malformed case rejected with its code, PCL adapter.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cornfusion/common/pcl_conversions.hpp"
#include "cornfusion/common/point_cloud2.hpp"

namespace cornfusion::common {
namespace {

namespace pfc = sensor_msgs::msg::PointField_Constants;

sensor_msgs::msg::PointCloud2 lidar_like(std::size_t n) {
  auto msg = make_point_cloud2(std_msgs::msg::Header(),
                               {{"x", pfc::FLOAT32}, {"y", pfc::FLOAT32}, {"z", pfc::FLOAT32},
                                {"intensity", pfc::FLOAT32}, {"ring", pfc::UINT16}, {"time", pfc::FLOAT32}},
                               n);
  PointCloud2Writer w(msg);
  for (std::size_t i = 0; i < n; ++i) {
    w.set_xyz(i, Eigen::Vector3f(static_cast<float>(i), -0.5f * static_cast<float>(i), 1.25f));
    w.set(w.field("intensity"), i, 10.0 + static_cast<double>(i));
    w.set(w.field("ring"), i, static_cast<double>(i % 16));
    w.set(w.field("time"), i, 1e-4 * static_cast<double>(i));
  }
  return msg;
}

MessageErrorCode code_of(const sensor_msgs::msg::PointCloud2& msg) {
  try {
    PointCloud2View view(msg);
    (void)read_xyz(msg);
  } catch (const MessageError& e) {
    return e.code();
  }
  ADD_FAILURE() << "expected a MessageError";
  return MessageErrorCode::kBadIntrinsics;
}

TEST(PointCloud2View, ReadsFieldsByName) {
  const auto msg = lidar_like(20);
  const PointCloud2View view(msg);
  ASSERT_EQ(view.size(), 20u);
  EXPECT_EQ(msg.point_step(), 22u);  // 5 float32 + 1 uint16, packed
  EXPECT_EQ(view.xyz(7), Eigen::Vector3f(7.0f, -3.5f, 1.25f));
  EXPECT_EQ(view.value(view.field("ring"), 19), 3.0);
  EXPECT_DOUBLE_EQ(view.value(view.field("intensity"), 4), 14.0);
  EXPECT_EQ(view.find("rgb"), nullptr);
}

TEST(PointCloud2View, HonoursRowStepPadding) {
  // An organised 2x3 cloud whose rows carry 4 bytes of padding.
  auto msg = make_point_cloud2(std_msgs::msg::Header(), {{"x", pfc::FLOAT64}, {"y", pfc::FLOAT64}, {"z", pfc::FLOAT64}}, 6);
  std::vector<uint8_t> padded;
  for (int row = 0; row < 2; ++row) {
    for (int col = 0; col < 3; ++col) {
      const double v[3] = {row * 10.0 + col, 0.0, -1.0};
      const auto* b = reinterpret_cast<const uint8_t*>(v);
      padded.insert(padded.end(), b, b + 24);
    }
    padded.insert(padded.end(), 4, 0xEE);
  }
  msg.height(2);
  msg.width(3);
  msg.row_step(3 * 24 + 4);
  msg.data(padded);
  const PointCloud2View view(msg);
  EXPECT_FLOAT_EQ(view.xyz(4).x(), 11.0f);  // row 1, col 1
  EXPECT_FLOAT_EQ(view.xyz(5).x(), 12.0f);
}

TEST(PointCloud2View, EmptyCloudIsValid) {
  const auto msg = make_point_cloud2(std_msgs::msg::Header(), {{"x", pfc::FLOAT32}, {"y", pfc::FLOAT32}, {"z", pfc::FLOAT32}}, 0);
  EXPECT_EQ(PointCloud2View(msg).size(), 0u);
  EXPECT_TRUE(read_xyz(msg).points.empty());
  sensor_msgs::msg::PointCloud2 blank;  // default constructed: no fields, no data
  EXPECT_EQ(PointCloud2View(blank).size(), 0u);
}

TEST(PointCloud2Malformed, TruncatedData) {
  auto msg = lidar_like(10);
  msg.data().resize(msg.data().size() - 1);
  EXPECT_EQ(code_of(msg), MessageErrorCode::kTruncatedData);
}

TEST(PointCloud2Malformed, ExtraDataIsInconsistent) {
  auto msg = lidar_like(10);
  msg.data().push_back(0);
  EXPECT_EQ(code_of(msg), MessageErrorCode::kInconsistentStep);
}

TEST(PointCloud2Malformed, RowStepSmallerThanWidthTimesPointStep) {
  auto msg = lidar_like(10);
  msg.row_step(msg.row_step() - 1);
  msg.data().resize(msg.row_step());
  EXPECT_EQ(code_of(msg), MessageErrorCode::kInconsistentStep);
}

TEST(PointCloud2Malformed, FieldBeyondPointStep) {
  auto msg = lidar_like(10);
  msg.fields()[5].offset(20);  // float32 at 20..24 > point_step 22
  EXPECT_EQ(code_of(msg), MessageErrorCode::kInconsistentStep);
}

TEST(PointCloud2Malformed, ZeroPointStepWithPoints) {
  auto msg = lidar_like(4);
  msg.point_step(0);
  msg.fields().clear();
  EXPECT_EQ(code_of(msg), MessageErrorCode::kZeroSize);
}

TEST(PointCloud2Malformed, DataWithZeroWidth) {
  auto msg = lidar_like(4);
  msg.width(0);
  EXPECT_EQ(code_of(msg), MessageErrorCode::kZeroSize);
}

TEST(PointCloud2Malformed, HugeDimensionsDoNotOverflow) {
  auto msg = lidar_like(4);
  msg.width(std::numeric_limits<uint32_t>::max());
  msg.height(std::numeric_limits<uint32_t>::max());
  msg.row_step(std::numeric_limits<uint32_t>::max());
  EXPECT_EQ(code_of(msg), MessageErrorCode::kInconsistentStep);
}

TEST(PointCloud2Malformed, InvalidDatatypeCountAndDuplicates) {
  auto msg = lidar_like(4);
  msg.fields()[4].datatype(9);
  EXPECT_EQ(code_of(msg), MessageErrorCode::kBadField);
  msg = lidar_like(4);
  msg.fields()[4].count(0);
  EXPECT_EQ(code_of(msg), MessageErrorCode::kBadField);
  msg = lidar_like(4);
  msg.fields()[1].name("x");
  EXPECT_EQ(code_of(msg), MessageErrorCode::kBadField);
}

TEST(PointCloud2Malformed, BigEndian) {
  auto msg = lidar_like(4);
  msg.is_bigendian(true);
  EXPECT_EQ(code_of(msg), MessageErrorCode::kBigEndian);
}

TEST(PointCloud2Malformed, MissingXyzOrNonFloatXyz) {
  auto msg = lidar_like(4);
  msg.fields()[2].name("w");
  EXPECT_EQ(code_of(msg), MessageErrorCode::kMissingField);
  const PointCloud2View view(msg);
  EXPECT_THROW(view.field("z"), MessageError);
  EXPECT_THROW(view.xyz(0), MessageError);
  msg = lidar_like(4);
  msg.fields()[0].datatype(pfc::INT32);
  EXPECT_EQ(code_of(msg), MessageErrorCode::kBadField);
}

TEST(PointCloud2Malformed, NonFinitePointsAreDroppedOrRejected) {
  auto msg = lidar_like(5);
  {
    PointCloud2Writer w(msg);
    w.set_xyz(1, Eigen::Vector3f(std::numeric_limits<float>::quiet_NaN(), 0, 0));
    w.set_xyz(3, Eigen::Vector3f(0, std::numeric_limits<float>::infinity(), 0));
  }
  const XyzPoints kept = read_xyz(msg);
  EXPECT_EQ(kept.points.size(), 3u);
  EXPECT_EQ(kept.dropped_non_finite, 2u);
  try {
    (void)read_xyz(msg, NonFinitePolicy::kThrow);
    ADD_FAILURE() << "expected kNonFinite";
  } catch (const MessageError& e) {
    EXPECT_EQ(e.code(), MessageErrorCode::kNonFinite);
    EXPECT_STREQ(to_string(e.code()), "non_finite");
  }
}

TEST(PointCloud2View, OutOfRangeAccessThrows) {
  const auto msg = lidar_like(3);
  const PointCloud2View view(msg);
  EXPECT_THROW(view.xyz(3), std::out_of_range);
  EXPECT_THROW(view.value(view.field("x"), 0, 1), std::out_of_range);
}

TEST(PclConversions, RoundTripKeepsPointsAndIntensity) {
  const auto msg = lidar_like(50);
  pcl::PointCloud<pcl::PointXYZI> cloud;
  const auto stats = to_pcl(msg, cloud);
  EXPECT_EQ(stats.dropped_non_finite, 0u);
  ASSERT_EQ(cloud.size(), 50u);
  EXPECT_FLOAT_EQ(cloud[9].x, 9.0f);
  EXPECT_FLOAT_EQ(cloud[9].intensity, 19.0f);
  const auto back = from_pcl(cloud, msg.header());
  pcl::PointCloud<pcl::PointXYZI> again;
  to_pcl(back, again);
  ASSERT_EQ(again.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(again[i].getVector3fMap(), cloud[i].getVector3fMap());
    EXPECT_EQ(again[i].intensity, cloud[i].intensity);
  }
}

TEST(PclConversions, OrganisedCloudStaysOrganised) {
  pcl::PointCloud<pcl::PointXYZ> cloud(4, 3);
  for (std::size_t i = 0; i < cloud.size(); ++i) cloud[i] = pcl::PointXYZ(static_cast<float>(i), 0, 0);
  cloud[5].x = std::numeric_limits<float>::quiet_NaN();
  const auto msg = from_pcl(cloud, std_msgs::msg::Header());
  EXPECT_EQ(msg.width(), 4u);
  EXPECT_EQ(msg.height(), 3u);
  EXPECT_FALSE(msg.is_dense());
  pcl::PointCloud<pcl::PointXYZ> back;
  EXPECT_EQ(to_pcl(msg, back).dropped_non_finite, 1u);
  EXPECT_EQ(back.size(), 11u);
}

TEST(PclConversions, MissingIntensityIsReported) {
  const auto msg = make_xyz_cloud(std_msgs::msg::Header(), {Eigen::Vector3f(1, 2, 3)});
  pcl::PointCloud<pcl::PointXYZI> cloud;
  try {
    to_pcl(msg, cloud);
    ADD_FAILURE() << "expected kMissingField";
  } catch (const MessageError& e) {
    EXPECT_EQ(e.code(), MessageErrorCode::kMissingField);
  }
  pcl::PointCloud<pcl::PointXYZ> xyz;
  to_pcl(msg, xyz);
  ASSERT_EQ(xyz.size(), 1u);
  EXPECT_FLOAT_EQ(xyz[0].z, 3.0f);
}

}  // namespace
}  // namespace cornfusion::common
