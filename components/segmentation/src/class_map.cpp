#include "cornfusion/segmentation/class_map.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "cornfusion/segmentation/errors.hpp"

namespace cornfusion::segmentation {
namespace {

SegmentationError bad(const std::string& what) { return SegmentationError(SegmentationErrorCode::kClassMap, what); }

}  // namespace

ClassMap ClassMap::parse(const std::string& yaml_text) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw bad(std::string("class map: malformed YAML: ") + e.what());
  }
  if (!root.IsMap()) throw bad("class map: expected a mapping with 'classes'");
  ClassMap m;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>("");
    if (key != "classes" && key != "names") throw bad("class map: unknown key '" + key + "' (classes, names)");
  }
  const YAML::Node classes = root["classes"];
  if (!classes || !classes.IsMap() || classes.size() == 0) {
    throw bad("class map: 'classes' must map model class names to leaf / stalk");
  }
  for (const auto& kv : classes) {
    if (!kv.first.IsScalar() || !kv.second.IsScalar()) throw bad("class map: 'classes' entries must be name: leaf|stalk");
    const std::string from = kv.first.as<std::string>();
    const std::string to = kv.second.as<std::string>();
    if (to == "leaf") {
      m.classes[from] = common::ObjectClass::kLeaf;
    } else if (to == "stalk") {
      m.classes[from] = common::ObjectClass::kStalk;
    } else {
      throw bad("class map: '" + from + "' maps to '" + to + "' (leaf or stalk expected)");
    }
  }
  if (const YAML::Node names = root["names"]) {
    if (!names.IsSequence()) throw bad("class map: 'names' must be a list of the model's class names");
    for (const auto& n : names) {
      if (!n.IsScalar()) throw bad("class map: 'names' entries must be strings");
      m.names.push_back(n.as<std::string>());
    }
  }
  return m;
}

ClassMap ClassMap::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw bad("class map file '" + path + "' cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return parse(ss.str());
  } catch (const SegmentationError& e) {
    throw bad("'" + path + "': " + e.what());
  }
}

std::vector<common::ObjectClass> ClassMap::resolve(const std::vector<std::string>& model_names) const {
  std::vector<common::ObjectClass> out(model_names.size(), common::ObjectClass::kUnknown);
  for (const auto& [name, cls] : classes) {
    const auto it = std::find(model_names.begin(), model_names.end(), name);
    if (it == model_names.end()) {
      std::string all;
      for (std::size_t i = 0; i < model_names.size() && i < 12; ++i) all += (i ? ", " : "") + model_names[i];
      if (model_names.size() > 12) all += ", ...";
      throw bad("class map names '" + name + "', which the model does not have (its classes: " + all + ")");
    }
    out[static_cast<std::size_t>(it - model_names.begin())] = cls;
  }
  return out;
}

}  // namespace cornfusion::segmentation
