// The metadata of an ONNX model file (ModelProto.metadata_props), read without protobuf or OpenCV: an
// Ultralytics export stores its class names there ("names": "{0: 'person', 1: 'bicycle', ...}"), its input
// size ("imgsz": "[320, 320]") and task ("task": "segment"). OpenCV DNN does not expose them.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace cornfusion::segmentation {

/// The key/value pairs of ModelProto.metadata_props (field 14) of serialised ONNX bytes; a repeated key
/// keeps its last value. Every other field is skipped by its wire type, so a large graph costs nothing.
/// Empty bytes or a model without metadata give an empty map.
/// @throws std::invalid_argument for bytes that are no well-formed protobuf message (a truncated or
/// overlong field, an invalid wire type).
std::map<std::string, std::string> parse_onnx_metadata(const std::string& bytes);

/// parse_onnx_metadata() of the file at `path`.
/// @throws std::invalid_argument if the file cannot be read or is malformed (the message names the path).
std::map<std::string, std::string> read_onnx_metadata(const std::string& path);

/// The class names of an Ultralytics "names" value, a Python dict literal {index: 'name', ...} (names in
/// single or double quotes, backslash escapes kept literally), ordered by index.
/// An empty string or "{}" gives an empty list.
/// @throws std::invalid_argument for a malformed literal or indices that are not exactly 0..n-1.
std::vector<std::string> parse_class_names(const std::string& names_value);

/// The square input size of an Ultralytics "imgsz" value ("[320, 320]" or "320"); 0 if absent or not square.
int parse_imgsz(const std::string& imgsz_value);

}  // namespace cornfusion::segmentation
