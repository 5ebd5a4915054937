#include "launch_params.hpp"

#include <optional>
#include <vector>

namespace cornfusion::runtime::launch_detail {

namespace {

// ParameterSchema::to_text() without its trailing newline.
std::string schema_text(const ParameterSchema& schema) {
  std::string text = schema.to_text();
  while (!text.empty() && text.back() == '\n') text.pop_back();
  return text;
}

// The declaration line of one parameter, as `corn component list --params` shows it.
std::string declaration(const ParamDescriptor& d) {
  ParameterSchema one;
  one.add(d);
  std::string text = schema_text(one);
  text.erase(0, text.find_first_not_of(' '));
  return text;
}

ParamType element_type(ParamType list) {
  switch (list) {
    case ParamType::kIntList: return ParamType::kInt;
    case ParamType::kDoubleList: return ParamType::kDouble;
    case ParamType::kStringList: return ParamType::kString;
    default: return list;
  }
}

bool is_list(ParamType t) {
  return t == ParamType::kIntList || t == ParamType::kDoubleList || t == ParamType::kStringList;
}

// A scalar of type `t` (not a list type), or nullopt if `v` is not one.
std::optional<ParamValue> scalar_value(const Value& v, ParamType t) {
  if (t == ParamType::kString) {
    if (v.substituted) return ParamValue(v.raw);
    if (v.kind == Value::Kind::kScalar) return ParamValue(v.text);
    return std::nullopt;
  }
  if (v.kind != Value::Kind::kScalar || v.quoted) return std::nullopt;
  switch (t) {
    case ParamType::kBool:
      if (const auto b = parse_bool(v.text)) return ParamValue(*b);
      break;
    case ParamType::kInt:
      if (const auto i = parse_int(v.text)) return ParamValue(*i);
      break;
    case ParamType::kDouble:
      if (const auto x = parse_double(v.text)) return ParamValue(*x);
      break;
    default:
      break;
  }
  return std::nullopt;
}

[[noreturn]] void wrong_type(const Value& v, const ParamDescriptor& d, const std::string& class_name,
                             const std::string& element) {
  const ParamType expected = element.empty() ? d.type : element_type(d.type);
  fail(v.at, "parameter '" + d.name + "' of " + class_name + element + ": expected " + to_string(expected) + ", got " +
                 describe(v) + "\n  declared: " + declaration(d));
}

}  // namespace

ParamValue to_param_value(const Value& v, const ParamDescriptor& d, const std::string& class_name) {
  ParamValue value;
  if (!is_list(d.type)) {
    const auto x = scalar_value(v, d.type);
    if (!x) wrong_type(v, d, class_name, "");
    value = *x;
  } else {
    if (v.kind != Value::Kind::kSequence) wrong_type(v, d, class_name, "");
    std::vector<int64_t> ints;
    std::vector<double> doubles;
    std::vector<std::string> strings;
    for (std::size_t i = 0; i < v.items.size(); ++i) {
      const auto x = scalar_value(v.items[i], element_type(d.type));
      if (!x) wrong_type(v.items[i], d, class_name, ", element " + std::to_string(i));
      if (const auto* p = std::get_if<int64_t>(&*x)) ints.push_back(*p);
      if (const auto* p = std::get_if<double>(&*x)) doubles.push_back(*p);
      if (const auto* p = std::get_if<std::string>(&*x)) strings.push_back(*p);
    }
    if (d.type == ParamType::kIntList) value = ints;
    else if (d.type == ParamType::kDoubleList) value = doubles;
    else value = strings;
  }
  if (const std::string why = d.check(value); !why.empty()) {
    fail(v.at, "parameter '" + d.name + "' of " + class_name + ": " + why + "\n  declared: " + declaration(d));
  }
  return value;
}

void read_parameters(const YAML::Node& node, const Where& at, const std::string& what, const ComponentClass& cls,
                     const Substituter& subst, std::map<std::string, ParamValue>& values,
                     std::map<std::string, Where>* where) {
  for (const Entry& e : map_entries(node, at, what, {})) {
    const ParamDescriptor* d = cls.parameters.find(e.key);
    if (d == nullptr) {
      std::vector<std::string> names;
      for (const ParamDescriptor& p : cls.parameters.params()) names.push_back(p.name);
      fail(e.key_at, "unknown parameter '" + e.key + "' for " + cls.name + did_you_mean(e.key, names) +
                         "; declared parameters:\n" + schema_text(cls.parameters));
    }
    values[e.key] = to_param_value(read_value(e.value, e.value_at, subst), *d, cls.name);
    if (where != nullptr) (*where)[e.key] = e.value_at;
  }
}

}  // namespace cornfusion::runtime::launch_detail
