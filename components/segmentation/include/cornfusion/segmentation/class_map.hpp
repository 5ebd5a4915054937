// Model classes -> corn_msgs object classes (leaf / stalk), from a YAML file (config/segmentation/*.yaml):
//
//   classes:            # model class name: leaf | stalk; classes not listed are dropped
//     leaf: leaf
//     stalk: stalk
//   names: [leaf, stalk]  # optional: the model's classes in index order, for a model without ONNX metadata
#pragma once

#include <map>
#include <string>
#include <vector>

#include "cornfusion/common/instances.hpp"

namespace cornfusion::segmentation {

struct ClassMap {
  std::map<std::string, common::ObjectClass> classes;  ///< model class name -> leaf / stalk
  std::vector<std::string> names;                       ///< fallback model class names (may be empty)

  /// Parses the YAML text of a class map.
  /// @throws SegmentationError kClassMap for malformed YAML, a missing or empty `classes` map, a target
  /// other than leaf / stalk, or a `names` entry that is not a string.
  static ClassMap parse(const std::string& yaml_text);
  /// parse() of the file at `path`. @throws SegmentationError kClassMap (also for an unreadable file).
  static ClassMap load(const std::string& path);

  /// The object class of every model class (kUnknown = dropped), for a model with `model_names`.
  /// @throws SegmentationError kClassMap when the map names a class the model does not have (a typo would
  /// otherwise silently drop every detection).
  std::vector<common::ObjectClass> resolve(const std::vector<std::string>& model_names) const;
};

}  // namespace cornfusion::segmentation
