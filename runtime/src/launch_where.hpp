// Internal to the launch loader: positions in files and the error that names them.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

namespace cornfusion::runtime::launch_detail {

/// A place in a launch or parameter file: 1-based line and column (0 = unknown).
struct Where {
  std::string file;
  int line = 0;
  int column = 0;
};

/// The place of a yaml-cpp mark (0-based) in `file`; unknown if the mark is (yaml-cpp's null mark).
Where where(const std::string& file, const YAML::Mark& mark);

/// Where `node` starts in `fallback.file`; `fallback` for a null node or one without a position.
Where position_of(const YAML::Node& node, const Where& fallback);

/// @throws LaunchError(at.file, at.line, at.column, message), always.
[[noreturn]] void fail(const Where& at, const std::string& message);

}  // namespace cornfusion::runtime::launch_detail
