// Point cloud files for the offline tool (`corn stalks`) and tests: our own readers, no PCL.
//   PCD  (PCL's format, v0.5-0.7): DATA ascii or binary (little-endian); fields x y z required,
//        an optional integer-valued field "label"; binary_compressed is not read.
//   PLY  format ascii, binary_little_endian or binary_big_endian; element "vertex" with x y z
//        (any scalar type), an optional label property ("label", "scalar_label", "class" or
//        "classification"); other elements (faces, lists) are skipped.
//   text whitespace / comma separated numbers, one point a line; '#' and '//' lines and blank
//        lines skipped. Columns: 3 = x y z; 4 = x y z label; 6 = x y z r g b; 7 = x y z r g b label;
//        any other count >= 3: x y z, the rest ignored.
// The format is recognised from the content ("ply" first line; a PCD header line first), not from
// the name. Labels must be integers (in whatever type the file stores them). Non-finite coordinates
// are kept (fill_dbscan() skips and counts them).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace cornfusion::stalks {

struct LabelledCloud {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::int64_t> labels;  ///< one per point, or empty when the file has no label
  std::string format;                ///< "pcd ascii", "pcd binary", "ply ascii", "ply binary_little_endian", ...
};

/// Reads `path`. An empty cloud (a valid header and no points) is not an error.
/// @throws StalksError: kFileNotFound (no such file), kUnreadableFile (a directory, no permission,
///         read error), kBadFormat (malformed or truncated content: the message names the line or
///         byte offset), kUnsupportedFormat (PCD binary_compressed).
LabelledCloud read_cloud_file(const std::string& path);

/// Writes `cloud` as whitespace text (x y z [label], 17 significant digits): what read_cloud_file()
/// reads back exactly. @throws StalksError(kUnreadableFile) if the file cannot be written.
void write_text_cloud(const std::string& path, const LabelledCloud& cloud);

}  // namespace cornfusion::stalks
