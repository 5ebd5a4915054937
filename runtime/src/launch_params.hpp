// Internal to the launch loader: parameter values read from YAML by a class's declared schema.
#pragma once

#include <yaml-cpp/yaml.h>

#include <map>
#include <string>

#include "cornfusion/runtime/parameters.hpp"
#include "cornfusion/runtime/registry.hpp"
#include "launch_substitution.hpp"
#include "launch_yaml.hpp"

namespace cornfusion::runtime::launch_detail {

/// `v` as a value of the declared parameter `d` of class `class_name`: converted by d.type (a YAML
/// int is accepted for a double; a scalar for a string; lists for list types, element by
/// element), then checked by d.check() (range, choices).
/// @throws LaunchError at the value (or the list element): wrong type, outside the range, not a
///         choice; the message shows the declaration.
ParamValue to_param_value(const Value& v, const ParamDescriptor& d, const std::string& class_name);

/// Reads the mapping `node` of `param: value` (a component's `parameters:` or a parameter file)
/// for class `cls` into `values`, replacing values already there.
/// @param what  what the mapping is, for messages ("parameters", "parameter file config/x.yaml").
/// `where` (if given) gets the place of every value read, replacing places already there.
/// @throws LaunchError: not a mapping, duplicate or undeclared names (the declared ones listed), and
///         everything to_param_value() throws.
void read_parameters(const YAML::Node& node, const Where& at, const std::string& what, const ComponentClass& cls,
                     const Substituter& subst, std::map<std::string, ParamValue>& values,
                     std::map<std::string, Where>* where = nullptr);

}  // namespace cornfusion::runtime::launch_detail
