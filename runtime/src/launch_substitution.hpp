// Internal to the launch loader: $(arg name), $(env NAME) and $(env NAME default) in scalars.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "launch_where.hpp"

namespace cornfusion::runtime::launch_detail {

/// Resolves substitutions in the text of one scalar.
///
/// `$(arg name)` is the value of a declared argument; `$(env NAME)` the environment variable
/// (an error if unset; set-but-empty is ""); `$(env NAME default words)` falls back to the rest
/// of the parentheses. Substitutions nest (`$(env ROBOT $(arg robot))`). Text outside `$(...)`
/// is kept as it is.
class Substituter {
 public:
  /// @param values    arguments resolved so far (referenced, must outlive this).
  /// @param declared  every argument the file declares (for "used before it is declared").
  Substituter(const std::map<std::string, std::string>& values, std::vector<std::string> declared);

  /// Whether `text` contains a substitution at all.
  static bool contains(const std::string& text);

  /// `text` with every substitution replaced.
  /// @throws LaunchError at `at`: an undeclared argument (the declared ones listed), an unset
  ///         variable, an unknown command (only arg and env exist), unbalanced parentheses.
  std::string apply(const std::string& text, const Where& at) const;

 private:
  std::string evaluate(const std::string& inner, const std::string& whole, const Where& at) const;

  const std::map<std::string, std::string>& values_;
  std::vector<std::string> declared_;
};

}  // namespace cornfusion::runtime::launch_detail
