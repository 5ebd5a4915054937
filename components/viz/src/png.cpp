#include "cornfusion/viz/png.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "util.hpp"

namespace cornfusion::viz {

cv::Mat to_bgr(const cv::Mat& image, ChannelOrder order) {
  if (image.empty()) return cv::Mat();
  cv::Mat out;
  switch (image.type()) {
    case CV_8UC1:
      cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
      break;
    case CV_8UC3:
      if (order == ChannelOrder::kRgb) {
        cv::cvtColor(image, out, cv::COLOR_RGB2BGR);
      } else {
        out = image.clone();
      }
      break;
    case CV_8UC4:
      cv::cvtColor(image, out, order == ChannelOrder::kRgb ? cv::COLOR_RGBA2BGR : cv::COLOR_BGRA2BGR);
      break;
    default:
      detail::fail("to_bgr", "image must be CV_8UC1, CV_8UC3 or CV_8UC4, got " + detail::type_name(image.type()));
  }
  return out;
}

void write_png(const std::string& path, const cv::Mat& image, ChannelOrder order) {
  constexpr const char* kFn = "write_png";
  if (image.empty()) detail::fail(kFn, "empty image for '" + path + "'");
  cv::Mat encoded_src;
  switch (image.type()) {
    case CV_8UC1:
    case CV_16UC1:
      encoded_src = image;
      break;
    case CV_8UC3:
      if (order == ChannelOrder::kRgb) {
        cv::cvtColor(image, encoded_src, cv::COLOR_RGB2BGR);
      } else {
        encoded_src = image;
      }
      break;
    case CV_8UC4:
      if (order == ChannelOrder::kRgb) {
        cv::cvtColor(image, encoded_src, cv::COLOR_RGBA2BGRA);
      } else {
        encoded_src = image;
      }
      break;
    default:
      detail::fail(kFn, "image must be CV_8UC1, CV_16UC1, CV_8UC3 or CV_8UC4, got " + detail::type_name(image.type()) +
                            " (for '" + path + "')");
  }
  std::vector<uint8_t> bytes;
  try {
    if (!cv::imencode(".png", encoded_src, bytes, {cv::IMWRITE_PNG_COMPRESSION, 3})) {
      throw std::runtime_error("write_png: PNG encoding failed for '" + path + "'");
    }
  } catch (const cv::Exception& e) {
    throw std::runtime_error("write_png: PNG encoding failed for '" + path + "': " + e.what());
  }
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw std::runtime_error("write_png: cannot open '" + path + "': " + std::strerror(errno));
  file.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  file.close();
  if (!file) throw std::runtime_error("write_png: writing '" + path + "' failed: " + std::strerror(errno));
}

}  // namespace cornfusion::viz
