#include "cornfusion/segmentation/contours.hpp"

#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace cornfusion::segmentation {

std::vector<common::Contour> outer_contours(const cv::Mat& mask, cv::Point offset) {
  std::vector<common::Contour> out;
  if (mask.empty()) return out;
  if (mask.type() != CV_8UC1) throw std::invalid_argument("outer_contours: CV_8UC1 mask expected");
  std::vector<std::vector<cv::Point>> raw;
  cv::findContours(mask.clone(), raw, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE, offset);
  for (const auto& r : raw) {
    if (r.size() < 3) continue;
    common::Contour c;
    c.reserve(r.size());
    for (const auto& p : r) c.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace cornfusion::segmentation
