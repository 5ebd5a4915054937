#include "cornfusion/common/image.hpp"

#include <cstdint>
#include <cstring>

#include <opencv2/core.hpp>

namespace cornfusion::common {

int cv_type_of_encoding(const std::string& encoding) {
  if (encoding == "rgb8" || encoding == "bgr8") return CV_8UC3;
  if (encoding == "mono8") return CV_8UC1;
  if (encoding == "16UC1") return CV_16UC1;
  if (encoding == "32FC1") return CV_32FC1;
  if (encoding == "32SC1") return CV_32SC1;
  throw MessageError(MessageErrorCode::kUnsupportedEncoding,
                     "Image encoding '" + encoding + "' is not supported (rgb8, bgr8, mono8, 16UC1, 32FC1, 32SC1)");
}

cv::Mat to_mat(const sensor_msgs::msg::Image& msg) {
  using E = MessageErrorCode;
  const int type = cv_type_of_encoding(msg.encoding());
  if (msg.width() == 0 || msg.height() == 0) {
    throw MessageError(E::kZeroSize, "Image is " + std::to_string(msg.width()) + "x" + std::to_string(msg.height()));
  }
  const std::size_t elem1 = CV_ELEM_SIZE1(type);
  const std::size_t pixel = CV_ELEM_SIZE(type);
  if (msg.is_bigendian() && elem1 > 1) throw MessageError(E::kBigEndian, "Image '" + msg.encoding() + "' is big-endian");
  const uint64_t min_step = uint64_t{msg.width()} * pixel;
  if (msg.step() < min_step) {
    throw MessageError(E::kInconsistentStep, "Image step " + std::to_string(msg.step()) + " < width*" +
                                                 std::to_string(pixel) + " = " + std::to_string(min_step));
  }
  if (msg.step() % elem1 != 0) {
    throw MessageError(E::kInconsistentStep, "Image step " + std::to_string(msg.step()) +
                                                 " is not a multiple of the element size " + std::to_string(elem1));
  }
  const uint64_t need = uint64_t{msg.step()} * msg.height();
  if (msg.data().size() < need) {
    throw MessageError(E::kTruncatedData, "Image data has " + std::to_string(msg.data().size()) +
                                              " bytes, step*height needs " + std::to_string(need));
  }
  // cv::Mat takes a non-const pointer; the contract above forbids writing through it.
  auto* data = const_cast<uint8_t*>(msg.data().data());
  return cv::Mat(static_cast<int>(msg.height()), static_cast<int>(msg.width()), type, data, msg.step());
}

sensor_msgs::msg::Image from_mat(const cv::Mat& mat, const std::string& encoding,
                                 const std_msgs::msg::Header& header) {
  const int type = cv_type_of_encoding(encoding);
  if (mat.empty()) throw MessageError(MessageErrorCode::kZeroSize, "from_mat: empty cv::Mat");
  if (mat.type() != type || mat.dims != 2) {
    throw MessageError(MessageErrorCode::kUnsupportedEncoding,
                       "from_mat: cv::Mat type " + std::to_string(mat.type()) + " does not match encoding '" +
                           encoding + "' (" + std::to_string(type) + ")");
  }
  sensor_msgs::msg::Image msg;
  msg.header(header);
  msg.height(static_cast<uint32_t>(mat.rows));
  msg.width(static_cast<uint32_t>(mat.cols));
  msg.encoding(encoding);
  msg.is_bigendian(0);
  const std::size_t row_bytes = static_cast<std::size_t>(mat.cols) * mat.elemSize();
  msg.step(static_cast<uint32_t>(row_bytes));
  msg.data().resize(row_bytes * static_cast<std::size_t>(mat.rows));
  if (mat.isContinuous()) {
    std::memcpy(msg.data().data(), mat.data, msg.data().size());
  } else {
    for (int r = 0; r < mat.rows; ++r) std::memcpy(msg.data().data() + r * row_bytes, mat.ptr(r), row_bytes);
  }
  return msg;
}

}  // namespace cornfusion::common
