// The report's PNG plots (plots.hpp): drawn bars and points land where the data say, in the series' colours; bad
// input is refused; write_plots writes one file per kind of series present.
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "cornfusion/evaluation/plots.hpp"

namespace {

namespace ce = cornfusion::evaluation;

/// Pixels of exactly colour c.
int pixels_of(const cv::Mat& img, const cv::Scalar& c) {
  cv::Mat mask;
  cv::inRange(img, c, c, mask);
  return cv::countNonZero(mask);
}

TEST(EvaluationPlots, BarHeightsFollowTheValues) {
  const cv::Mat a = ce::bar_chart("t", {"1", "2"}, {{"raw", {100.0, 50.0}}, {"post", {25.0, std::nan("")}}}, "ICP [%]", 0, 100);
  ASSERT_EQ(a.type(), CV_8UC3);
  const int raw = pixels_of(a, ce::series_colour(0)), post = pixels_of(a, ce::series_colour(1));
  // raw: a full and a half bar; post: one quarter bar (and one legend swatch each, 15 x 15 px).
  const int swatch = 15 * 15;
  ASSERT_GT(post - swatch, 0);
  EXPECT_NEAR(static_cast<double>(raw - swatch) / (post - swatch), 6.0, 0.3);
  EXPECT_THROW(ce::bar_chart("t", {"1"}, {{"raw", {1.0, 2.0}}}, "y", 0, 1), std::invalid_argument);
  EXPECT_THROW(ce::bar_chart("t", {"1"}, {{"raw", {1.0}}}, "y", 1, 1), std::invalid_argument);
}

TEST(EvaluationPlots, ScatterDrawsTheFinitePoints) {
  const cv::Mat none = ce::scatter_plot("t", {{"fused", {}, {}}}, "x", "y");
  const cv::Mat some = ce::scatter_plot("t", {{"fused", {50, 100, std::nan("")}, {1, 2, 3}}}, "x", "y");
  EXPECT_GT(pixels_of(some, ce::series_colour(0)), pixels_of(none, ce::series_colour(0)));
  EXPECT_THROW(ce::scatter_plot("t", {{"fused", {1.0}, {}}}, "x", "y"), std::invalid_argument);
}

TEST(EvaluationPlots, WritesOneFilePerKindOfSeries) {
  ce::EvaluationResult r;
  r.scenario = "test";
  r.group_name = "site";
  const std::string dir = ::testing::TempDir() + "/plots_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  EXPECT_TRUE(ce::write_plots(r, dir).empty());
  r.icp.push_back({"raw", "/a", {}});
  r.ranging.push_back({"fused", "/f", ce::RangingTally{}, 0, {}, {{0.8, 0.01}, {1.2, -0.02}}, {}});
  r.stalks.push_back({"fill_dbscan", "/s", {}, 0, 0, 0});
  const auto files = ce::write_plots(r, dir);
  ASSERT_EQ(files, (std::vector<std::string>{"icp.png", "ranging_error.png", "stalks.png"}));
  for (const auto& f : files) {
    const cv::Mat img = cv::imread(dir + "/" + f);
    EXPECT_EQ(img.cols, 900) << f;
    EXPECT_EQ(img.rows, 520) << f;
  }
  EXPECT_GT(pixels_of(cv::imread(dir + "/ranging_error.png"), ce::series_colour(0)), 15 * 15);
  std::filesystem::remove_all(dir);
}

}  // namespace
