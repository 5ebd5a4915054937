// Internal to the launch loader: YAML nodes read with their positions and substitutions applied,
// scalars converted by the type the reader asks for, and "file:line:column" errors.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "launch_substitution.hpp"
#include "launch_where.hpp"

namespace cornfusion::runtime::launch_detail {

/// A YAML value after substitution, with the place it was written.
///
/// Scalars are kept as text; the reader decides what they mean (a declared int reads "7" as 7).
/// A plain scalar that contained `$(...)` is re-read as YAML after substitution, so `$(arg n)` with
/// n = "7" is the int 7 and with n = "[1, 2]" a list; `raw` keeps the substituted text for readers
/// that want a string. A quoted scalar is always a string, substituted or not.
struct Value {
  enum class Kind { kNull, kScalar, kSequence, kMap };
  Kind kind = Kind::kNull;
  std::string text;           ///< kScalar: the scalar's text
  bool quoted = false;        ///< kScalar: written in quotes (or tagged !!str): a string, never a number
  bool substituted = false;   ///< the source scalar contained $(...)
  std::string raw;            ///< substituted: the text after substitution, before re-reading
  std::vector<Value> items;   ///< kSequence
  Where at;
};

/// Reads `node` (a scalar, sequence, map or null) applying `subst` to every scalar; positions come
/// from the node, or `fallback` where it has none (null values). Maps are not descended into.
/// @throws LaunchError for a bad substitution.
Value read_value(const YAML::Node& node, const Where& fallback, const Substituter& subst);

/// One `key: value` of a mapping.
struct Entry {
  std::string key;
  Where key_at;
  YAML::Node value;
  Where value_at;  ///< the value's position, or the key's where the value has none (`key:` alone)
};

/// The entries of a mapping, in file order. A null node is an empty mapping.
/// @param what     what the mapping is, for messages ("component", "dds").
/// @param allowed  the keys allowed (empty: any key).
/// @throws LaunchError for a non-mapping, a non-scalar key, a duplicate key, a key not in `allowed`.
std::vector<Entry> map_entries(const YAML::Node& node, const Where& at, const std::string& what,
                               const std::vector<std::string>& allowed);
/// The entry named `key`, or nullptr.
const Entry* find_entry(const std::vector<Entry>& entries, const std::string& key);

/// Typed readers of a Value. `what` names it in messages ("threads", "parameter 'seed'").
/// @throws LaunchError at the value when it has another type or breaks the bounds.
std::string as_string(const Value& v, const std::string& what);
bool as_bool(const Value& v, const std::string& what);
int64_t as_int(const Value& v, const std::string& what, std::optional<int64_t> min = std::nullopt,
               std::optional<int64_t> max = std::nullopt);
double as_double(const Value& v, const std::string& what, std::optional<double> min = std::nullopt);
std::vector<std::string> as_string_list(const Value& v, const std::string& what);
/// A string that must be one of `allowed`.
std::string as_choice(const Value& v, const std::string& what, const std::vector<std::string>& allowed);

/// YAML 1.2 core-schema scalars (what a plain scalar means), nullopt if `text` is not one.
std::optional<bool> parse_bool(const std::string& text);
std::optional<int64_t> parse_int(const std::string& text);     ///< 42, -7, +3, 0x2a, 0o52
std::optional<double> parse_double(const std::string& text);   ///< 1, 1.5, -2e-3, .5, .inf, -.inf, .nan

/// How a value reads in a message: `1.5`, `"7" (quoted)`, `a list`, `a map`, `no value`.
std::string describe(const Value& v);

/// "a, b, c".
std::string join(const std::vector<std::string>& items, const std::string& separator = ", ");
/// " (did you mean 'x'?)" for the candidate nearest to `name` if it is near enough, else "".
std::string did_you_mean(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace cornfusion::runtime::launch_detail
