// The demo's analytic row scan: ring geometry and stalk hits measured from the points.
#include <gtest/gtest.h>

#include <cmath>

#include "cornfusion/demo/row_scan.hpp"

namespace cornfusion::demo {
namespace {

TEST(RowScan, RingElevationsSpanTheVerticalFov) {
  const RowScanParams p;
  EXPECT_DOUBLE_EQ(ring_elevation_deg(p, 0), -15.0);
  EXPECT_DOUBLE_EQ(ring_elevation_deg(p, 15), 15.0);
  EXPECT_NEAR(ring_elevation_deg(p, 8) - ring_elevation_deg(p, 7), 2.0, 1e-12);
}

TEST(RowScan, EveryPointLiesOnItsBeamAndOnGroundOrAStalk) {
  RowScanParams p;
  p.points_per_ring = 360;
  const double robot_x = 0.13;
  const auto points = scan_row(p, robot_x);
  ASSERT_FALSE(points.empty());
  std::size_t stalks = 0;
  for (const auto& s : points) {
    const Eigen::Vector3d q = s.p_lidar_m.cast<double>();
    const double el = std::atan2(q.z(), std::hypot(q.x(), q.y())) * 180.0 / M_PI;
    ASSERT_NEAR(el, ring_elevation_deg(p, s.ring), 1e-3);
    if (s.on_stalk) {
      ++stalks;
      const double side = q.y() > 0 ? 1.0 : -1.0;
      const double k = std::round((q.x() + robot_x) / p.plant_spacing_m);
      const double d = std::hypot(q.x() + robot_x - k * p.plant_spacing_m, q.y() - side * p.row_spacing_m / 2);
      ASSERT_NEAR(d, p.stalk_radius_m, 1e-4);
    } else {
      ASSERT_NEAR(q.z(), -p.lidar_height_m, 1e-4);
    }
  }
  EXPECT_GT(stalks, 10u);
}

TEST(RowScan, SummaryFindsTheNearestStalksAhead) {
  RowScanParams p;
  p.points_per_ring = 1800;
  const auto points = scan_row(p, 0.0);
  std::vector<Eigen::Vector3f> xyz;
  std::vector<uint16_t> rings;
  for (const auto& s : points) {
    xyz.push_back(s.p_lidar_m);
    rings.push_back(s.ring);
  }
  const ScanSummary s = summarize_scan(xyz, rings, p.lidar_height_m);
  EXPECT_EQ(s.points, points.size());
  // The stalk at x = 0 beside the LiDAR is hit on its front half: its nearest forward x is ~0.
  EXPECT_GE(s.nearest_left_m, 0.0);
  EXPECT_LT(s.nearest_left_m, p.plant_spacing_m);
  EXPECT_GT(s.per_ring[0], 0u);
  EXPECT_GT(s.per_ring[15], 0u);
  EXPECT_EQ(summarize_scan({}, {}, 0.4).points, 0u);
}

TEST(RowScan, RejectsNonsenseGeometry) {
  RowScanParams p;
  p.plant_spacing_m = 0.0;
  EXPECT_THROW(scan_row(p, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace cornfusion::demo
