// PNG plots of an evaluation run (issue 8): leaf ICP per group (raw vs post-processed), the ranging error against
// the true distance per sensor mode, and stalk clustering success per group (FILL-DBSCAN vs the 3D baseline). Drawn
// with OpenCV (no plotting library here): axes with ticks, one colour per series, a legend.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cornfusion/evaluation/report.hpp"

namespace cornfusion::evaluation {

/// One series of a bar chart: a value per category (NaN: no bar).
struct BarSeries {
  std::string label;
  std::vector<double> values;
};

/// Grouped bars, one group per category, y from y_min to y_max. @throws std::invalid_argument if a series'
/// value count differs from the categories' or y_max <= y_min.
cv::Mat bar_chart(const std::string& title, const std::vector<std::string>& categories,
                  const std::vector<BarSeries>& series, const std::string& y_label, double y_min, double y_max);

struct ScatterSeries {
  std::string label;
  std::vector<double> x, y;  ///< same length; non-finite points are skipped
};

/// Points of every series over axes fitted to the finite data (x from 0, y from 0).
/// @throws std::invalid_argument if a series' x and y differ in length.
cv::Mat scatter_plot(const std::string& title, const std::vector<ScatterSeries>& series, const std::string& x_label,
                     const std::string& y_label);

/// The BGR colour of series k (the same in every plot).
cv::Scalar series_colour(std::size_t k);

/// Writes out_dir/icp.png (with ICP series), ranging_error.png (with ranging series), stalks.png (with stalk
/// series) and returns the file names written. @throws std::runtime_error when a file cannot be written.
std::vector<std::string> write_plots(const EvaluationResult& r, const std::string& out_dir);

}  // namespace cornfusion::evaluation
