// Helpers shared by the sources of cornfusion_viz (not installed, not public).
#pragma once

#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

namespace cornfusion::viz::detail {

/// "CV_8UC1", "CV_32FC3", ...
inline std::string type_name(int cv_type) { return cv::typeToString(cv_type); }

[[noreturn]] inline void fail(const char* function, const std::string& what) {
  throw std::invalid_argument(std::string(function) + ": " + what);
}

/// Throws "<function>: <what> must be <expected>, got <type>" unless image.type() == cv_type.
inline void require_type(const char* function, const char* what, const cv::Mat& image, int cv_type) {
  if (image.type() != cv_type) {
    fail(function, std::string(what) + " must be " + type_name(cv_type) + ", got " +
                       (image.empty() ? std::string("an empty image") : type_name(image.type())));
  }
}

inline void require_size(const char* function, const char* what, const cv::Mat& image, cv::Size size) {
  if (image.size() != size) {
    fail(function, std::string(what) + " is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                       ", expected " + std::to_string(size.width) + "x" + std::to_string(size.height));
  }
}

/// HSV (hue in degrees, any value, wrapped; saturation and value in [0, 1]) to 8-bit (B, G, R).
cv::Vec3b hsv_to_bgr(double hue_deg, double saturation, double value);

}  // namespace cornfusion::viz::detail
