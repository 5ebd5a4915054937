// sensor_msgs/Image <-> cv::Mat for the encodings the pipeline uses.
#pragma once

#include <string>

#include <opencv2/core/mat.hpp>

#include "cornfusion/common/message_error.hpp"
#include "sensor_msgs/msg/Image.h"

namespace cornfusion::common {

/// The OpenCV type (CV_8UC3, ...) of a supported encoding: "rgb8", "bgr8" (CV_8UC3), "mono8"
/// (CV_8UC1), "16UC1" (CV_16UC1, depth in millimetres), "32FC1" (CV_32FC1), "32SC1" (CV_32SC1, e.g. the
/// simulator's instance ids).
/// @throws MessageError kUnsupportedEncoding for any other encoding (the message lists the supported).
int cv_type_of_encoding(const std::string& encoding);

/// A cv::Mat viewing the message's pixels, without copying. The Mat aliases `msg.data()`: the
/// message must outlive it and it must not be written through (clone() for a copy).
/// Channel order is as in the message (an "rgb8" image gives an RGB Mat).
/// @throws MessageError kUnsupportedEncoding, kZeroSize (width or height 0), kBigEndian (a
/// multi-byte encoding flagged big-endian), kInconsistentStep (step < width * pixel size, or not a
/// multiple of the element size), kTruncatedData (data shorter than step * height; longer is fine).
cv::Mat to_mat(const sensor_msgs::msg::Image& msg);

/// An Image with a copy of `mat`'s pixels (rows packed: step = width * pixel size).
/// @throws MessageError kUnsupportedEncoding if `encoding` is unsupported or does not match mat.type(),
/// kZeroSize for an empty mat.
sensor_msgs::msg::Image from_mat(const cv::Mat& mat, const std::string& encoding,
                                 const std_msgs::msg::Header& header);

}  // namespace cornfusion::common
