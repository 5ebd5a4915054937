// Launch files: the graph as YAML (processes -> components), validated before anything starts.
// The schema, with examples, is docs/launch-files.md.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "cornfusion/runtime/component.hpp"
#include "cornfusion/runtime/container.hpp"

namespace cornfusion::runtime {

class ComponentRegistry;

/// A launch file error, always naming the place: what() is "file:line:column: message".
/// Line and column are 1-based; 0 where unknown (what() then leaves them out).
class LaunchError : public std::runtime_error {
 public:
  LaunchError(const std::string& file, int line, int column, const std::string& message);
  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }
  int column() const noexcept { return column_; }
  /// what() without the place.
  const std::string& message() const noexcept { return message_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string message_;
};

struct LaunchComponent {
  std::string class_name;
  ComponentOptions options;
  std::string file;  ///< where it was declared, for messages
  int line = 0;      ///< 1-based
  int column = 0;    ///< 1-based
};

struct LaunchProcess {
  std::string name;
  ContainerOptions container;       ///< process_name = name; dds from the file's `dds:` section
  std::vector<LaunchComponent> components;
  bool respawn = false;
  double respawn_delay_s = 1.0;     ///< first back-off; doubles per quick failure, at most 30 s
  int max_respawns = 10;            ///< then the launcher gives up on it (and fails)
  bool required = false;            ///< when it exits 0 on its own, the launcher stops the others (success)
};

struct LaunchDescription {
  std::string file;                              ///< the top-level file
  std::map<std::string, std::string> arguments;  ///< resolved values of every declared argument
  std::vector<LaunchProcess> processes;
  bool strict_graph = false;                     ///< graph check problems are errors, not warnings
};

/// Loads and validates a launch file: YAML syntax, unknown keys, arguments and `name:=value`
/// overrides, `$(arg x)` / `$(env X)` / `$(env X default)` substitution, includes, unknown
/// component classes (the error lists those available), unknown or wrongly typed parameters
/// (the error lists the declared ones), parameter files under config/.
/// @param overrides  "name:=value" strings from the command line.
/// @throws LaunchError with file:line:column for every problem found (the first one).
LaunchDescription load_launch_file(const std::string& path, const std::vector<std::string>& overrides,
                                   const ComponentRegistry& registry);

}  // namespace cornfusion::runtime
