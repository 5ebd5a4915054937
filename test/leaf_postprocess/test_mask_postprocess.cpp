// Mask post-processing (mask_postprocess.hpp): the opening removes specks (by reconstruction: without cutting a
// leaf), small blobs go, the polygon fit
// reaches the requested number of edges, instances without masks use their contours, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "cornfusion/leaf_postprocess/error.hpp"
#include "cornfusion/leaf_postprocess/mask_postprocess.hpp"
#include "cornfusion/leaf_postprocess/region.hpp"
#include "fixtures.hpp"

namespace cornfusion::leaf_postprocess {
namespace {

using test::set_of;

/// A leaf instance of a 60 x 30 ellipse mask at (200, 100) with seeded single-pixel specks around it.
common::Instance noisy_leaf() {
  common::Instance in;
  in.id = 4;
  in.object_class = common::ObjectClass::kLeaf;
  in.score = 0.8f;
  in.box = cv::Rect(200, 100, 80, 50);
  in.mask = cv::Mat::zeros(in.box.size(), CV_8UC1);
  cv::ellipse(in.mask, cv::Point(40, 25), cv::Size(30, 15), 0, 0, 360, cv::Scalar(255), cv::FILLED);
  for (int k = 0; k < 12; ++k) in.mask.at<uint8_t>((k * 7) % 50, (k * 13) % 6) = 255;  // specks in the left margin
  return in;
}

TEST(LeafMaskPostprocess, OpeningRemovesSpecksAndKeepsTheLeaf) {
  const MaskPostprocessResult r = postprocess_masks(set_of({noisy_leaf()}), MaskPostprocessParams{});
  ASSERT_EQ(r.instances.instances.size(), 1u);
  const common::Instance& out = r.instances.instances[0];
  ASSERT_EQ(out.contours.size(), 1u);
  EXPECT_LE(out.contours[0].size(), 24u);
  EXPECT_EQ(out.id, 4u);
  EXPECT_EQ(out.mask.size(), out.box.size());
  // Tight box around the ellipse (centre (240, 125), semi-axes 30 x 15).
  EXPECT_NEAR(out.box.x, 210, 1);
  EXPECT_NEAR(out.box.y, 110, 1);
  EXPECT_NEAR(out.box.width, 61, 2);
  // The polygon through boundary pixel centres: the ellipse's area less about half a pixel all round.
  const double ellipse = test::kPi * 30 * 15;
  EXPECT_NEAR(area_px2(region_of(out.contours)), ellipse, 0.06 * ellipse);
  EXPECT_NO_THROW(common::from_msg(common::to_msg(r.instances, std_msgs::msg::Header())));
}

// Two 20 x 20 px halves of one leaf joined by a neck 1 px wide and 10 px long (a leaf seen edge-on there), and a
// line 1 px wide, 30 px long apart from it (noise): the plain 3 px opening removes both the line and the neck
// and so cuts the leaf in two; by reconstruction (the default) a blob is kept whole if any of it survives.
TEST(LeafMaskPostprocess, OpeningByReconstructionRemovesNoiseButNeverCutsALeaf) {
  common::Instance in;
  in.id = 9;
  in.object_class = common::ObjectClass::kLeaf;
  in.box = cv::Rect(100, 100, 80, 40);
  in.mask = cv::Mat::zeros(in.box.size(), CV_8UC1);
  in.mask(cv::Rect(5, 5, 20, 20)).setTo(255);
  in.mask(cv::Rect(25, 14, 10, 1)).setTo(255);
  in.mask(cv::Rect(35, 5, 20, 20)).setTo(255);
  in.mask(cv::Rect(45, 35, 30, 1)).setTo(255);  // the line, 10 px below the leaf
  MaskPostprocessParams p;
  ASSERT_TRUE(p.open_by_reconstruction);
  ASSERT_EQ(p.open_kernel_px, 3);
  MaskPostprocessResult r = postprocess_masks(set_of({in}), p);
  ASSERT_EQ(r.instances.instances.size(), 1u);
  EXPECT_EQ(r.instances.instances[0].contours.size(), 1u);
  EXPECT_EQ(cv::countNonZero(r.instances.instances[0].mask), 2 * 400 + 10);  // the leaf, neck included, exactly
  p.open_by_reconstruction = false;
  r = postprocess_masks(set_of({in}), p);
  ASSERT_EQ(r.instances.instances.size(), 1u);
  EXPECT_EQ(r.instances.instances[0].contours.size(), 2u);                 // cut at the neck
  EXPECT_LT(cv::countNonZero(r.instances.instances[0].mask), 2 * 400);     // corners rounded too
}

TEST(LeafMaskPostprocess, BlobsBelowTheMinimumAreDroppedAndCounted) {
  common::Instance in = noisy_leaf();
  cv::rectangle(in.mask, cv::Rect(2, 40, 4, 4), cv::Scalar(255), cv::FILLED);  // 16 px < 20
  MaskPostprocessParams p;
  p.open_kernel_px = 0;
  const MaskPostprocessResult r = postprocess_masks(set_of({in}), p);
  ASSERT_EQ(r.instances.instances.size(), 1u);
  EXPECT_EQ(r.instances.instances[0].contours.size(), 1u);
  EXPECT_GE(r.dropped_blobs, 2u);
  // Nothing left at all: the instance is dropped.
  p.min_blob_px = 100000;
  const MaskPostprocessResult none = postprocess_masks(set_of({in}), p);
  EXPECT_TRUE(none.instances.instances.empty());
  EXPECT_EQ(none.dropped_instances, 1u);
}

TEST(LeafMaskPostprocess, KeepLargestBlobKeepsOneContour) {
  common::Instance in = noisy_leaf();
  cv::rectangle(in.mask, cv::Rect(2, 30, 7, 15), cv::Scalar(255), cv::FILLED);
  MaskPostprocessParams p;
  EXPECT_EQ(postprocess_masks(set_of({in}), p).instances.instances[0].contours.size(), 2u);
  p.keep_largest_blob = true;
  EXPECT_EQ(postprocess_masks(set_of({in}), p).instances.instances[0].contours.size(), 1u);
}

// The fit of a circle's 250-pixel boundary: at most N vertices, the tolerance falls as N grows, and the
// polygon approaches the contour (area of the fitted N-gon -> the contour's).
TEST(LeafMaskPostprocess, PolygonFitReachesTheRequestedEdgeCount) {
  cv::Mat m = cv::Mat::zeros(100, 100, CV_8UC1);
  cv::circle(m, cv::Point(50, 50), 40, cv::Scalar(255), cv::FILLED);
  std::vector<std::vector<cv::Point>> raw;
  cv::findContours(m, raw, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  Contour c;
  for (const cv::Point& q : raw[0]) c.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
  const double full = std::fabs(signed_area_px2(c));
  double last_eps = 1e300, last_error = 1e300;
  for (const int n : {4, 8, 16, 32, 64}) {
    const PolygonFit f = fit_polygon(c, n);
    EXPECT_LE(f.polygon.size(), static_cast<std::size_t>(n)) << n;
    EXPECT_GE(f.polygon.size(), static_cast<std::size_t>(n) * 3 / 4) << n;
    EXPECT_LT(f.epsilon_px, last_eps) << n;
    const double error = full - std::fabs(signed_area_px2(f.polygon));
    EXPECT_LT(error, last_error) << n;
    last_eps = f.epsilon_px;
    last_error = error;
  }
  EXPECT_EQ(fit_polygon(c, 100000).polygon, c);  // fits already
  EXPECT_THROW(fit_polygon(c, 2), std::invalid_argument);
}

TEST(LeafMaskPostprocess, InstanceWithoutMaskUsesItsContours) {
  common::Instance in = test::instance(2, {test::rect(50, 60, 40, 20)}, common::ObjectClass::kStalk, false);
  const MaskPostprocessResult r = postprocess_masks(set_of({in}), MaskPostprocessParams{});
  ASSERT_EQ(r.instances.instances.size(), 1u);
  EXPECT_EQ(r.instances.instances[0].object_class, common::ObjectClass::kStalk);
  EXPECT_NEAR(area_px2(region_of(r.instances.instances[0].contours)), 40.0 * 20.0, 0.05 * 800.0);
}

TEST(LeafMaskPostprocess, EmptyInstanceArrayGivesEmptyOutput) {
  const MaskPostprocessResult r = postprocess_masks(set_of({}), MaskPostprocessParams{});
  EXPECT_TRUE(r.instances.instances.empty());
  EXPECT_EQ(r.instances.image_height, 480);
}

TEST(LeafMaskPostprocess, BadInputThrowsCodedErrors) {
  const auto code = [](const common::InstanceSet& s) {
    try {
      postprocess_masks(s, MaskPostprocessParams{});
    } catch (const PostprocessError& e) {
      return e.code();
    }
    ADD_FAILURE() << "no PostprocessError";
    return PostprocessErrorCode::kBadContour;
  };
  common::Instance in = noisy_leaf();
  in.mask = cv::Mat::zeros(10, 10, CV_8UC1);  // not the box's size
  EXPECT_EQ(code(set_of({in})), PostprocessErrorCode::kBadMask);
  in = noisy_leaf();
  in.mask.convertTo(in.mask, CV_16UC1);
  EXPECT_EQ(code(set_of({in})), PostprocessErrorCode::kBadMask);
  in = noisy_leaf();
  in.box.x = 600;  // beyond the 640 px image
  EXPECT_EQ(code(set_of({in})), PostprocessErrorCode::kBadBox);
  EXPECT_EQ(code(set_of({noisy_leaf()}, 0, 0)), PostprocessErrorCode::kBadBox);
  common::Instance bad = test::instance(1, {test::rect(0, 0, 5, 5)}, common::ObjectClass::kLeaf, false);
  bad.contours[0][1].x = std::nanf("");
  EXPECT_EQ(code(set_of({bad})), PostprocessErrorCode::kBadContour);
  MaskPostprocessParams p;
  p.polygon_edges = 2;
  EXPECT_THROW(postprocess_masks(set_of({}), p), std::invalid_argument);
}

}  // namespace
}  // namespace cornfusion::leaf_postprocess
