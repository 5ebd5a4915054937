#include "cornfusion/runtime/parameters.hpp"

#include <cmath>
#include <sstream>

namespace cornfusion::runtime {
namespace {

std::string fmt_double(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

std::string interval(const ParamDescriptor& d) {
  return std::string(d.min && d.min_exclusive ? "(" : "[") + (d.min ? fmt_double(*d.min) : "-inf") + ", " +
         (d.max ? fmt_double(*d.max) : "inf") + (d.max && d.max_exclusive ? ")" : "]");
}

std::string check_number(const ParamDescriptor& d, double v) {
  if (!std::isfinite(v)) return "value " + fmt_double(v) + " is not a finite number";
  const bool below = d.min && (d.min_exclusive ? !(v > *d.min) : !(v >= *d.min));
  const bool above = d.max && (d.max_exclusive ? !(v < *d.max) : !(v <= *d.max));
  if (below || above) return "value " + fmt_double(v) + " is outside " + interval(d);
  return {};
}

std::string check_choice(const ParamDescriptor& d, const std::string& v) {
  if (d.choices.empty()) return {};
  for (const auto& c : d.choices) {
    if (c == v) return {};
  }
  std::string list;
  for (const auto& c : d.choices) list += (list.empty() ? "" : ", ") + c;
  return "value \"" + v + "\" is not one of: " + list;
}

}  // namespace

const char* to_string(ParamType type) noexcept {
  switch (type) {
    case ParamType::kBool: return "bool";
    case ParamType::kInt: return "int";
    case ParamType::kDouble: return "double";
    case ParamType::kString: return "string";
    case ParamType::kIntList: return "int[]";
    case ParamType::kDoubleList: return "double[]";
    case ParamType::kStringList: return "string[]";
  }
  return "?";
}

ParamType type_of(const ParamValue& value) noexcept { return static_cast<ParamType>(value.index()); }

namespace {
struct ValueText {
  std::string operator()(bool b) const { return b ? "true" : "false"; }
  std::string operator()(int64_t i) const { return std::to_string(i); }
  std::string operator()(double d) const { return fmt_double(d); }
  std::string operator()(const std::string& s) const { return "\"" + s + "\""; }
  template <typename T>
  std::string operator()(const std::vector<T>& v) const {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + (*this)(v[i]);
    return out + "]";
  }
};
}  // namespace

std::string to_string(const ParamValue& value) { return std::visit(ValueText{}, value); }

std::string ParamDescriptor::check(const ParamValue& value) const {
  if (type_of(value) != type) {
    return std::string("expected ") + runtime::to_string(type) + ", got " + runtime::to_string(type_of(value));
  }
  switch (type) {
    case ParamType::kInt: return check_number(*this, static_cast<double>(std::get<int64_t>(value)));
    case ParamType::kDouble: return check_number(*this, std::get<double>(value));
    case ParamType::kString: return check_choice(*this, std::get<std::string>(value));
    case ParamType::kIntList:
      for (int64_t v : std::get<std::vector<int64_t>>(value)) {
        if (auto why = check_number(*this, static_cast<double>(v)); !why.empty()) return why;
      }
      return {};
    case ParamType::kDoubleList:
      for (double v : std::get<std::vector<double>>(value)) {
        if (auto why = check_number(*this, v); !why.empty()) return why;
      }
      return {};
    case ParamType::kStringList:
      for (const auto& v : std::get<std::vector<std::string>>(value)) {
        if (auto why = check_choice(*this, v); !why.empty()) return why;
      }
      return {};
    case ParamType::kBool: return {};
  }
  return {};
}

const ParamDescriptor* ParameterSchema::find(const std::string& name) const noexcept {
  for (const auto& p : params_) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

ParamDescriptor& ParameterSchema::add(ParamDescriptor descriptor) {
  if (find(descriptor.name)) throw std::logic_error("parameter '" + descriptor.name + "' declared twice");
  params_.push_back(std::move(descriptor));
  return params_.back();
}

std::optional<std::pair<std::string, std::string>> ParameterSchema::first_failure(const ParamValues& values) const {
  for (const ParamCheck& c : checks_) {
    if (std::string why = c.check(values); !why.empty()) return std::make_pair(c.key, std::move(why));
  }
  return std::nullopt;
}

namespace {
/// Range and choices; `separator` between choices (" | " in text, ", " in Markdown tables, where | splits cells).
std::string constraints(const ParamDescriptor& p, const char* separator = " | ") {
  std::string c;
  if (p.min || p.max) c = interval(p);
  if (!p.choices.empty()) {
    for (const auto& ch : p.choices) c += (c.empty() ? "" : separator) + ch;
  }
  return c;
}
}  // namespace

std::string ParameterSchema::to_text() const {
  if (params_.empty()) return "  (no parameters)\n";
  std::string out;
  for (const auto& p : params_) {
    out += "  " + p.name + " (" + runtime::to_string(p.type) + ", default " + runtime::to_string(p.default_value) + ")";
    const std::string c = constraints(p);
    if (!c.empty()) out += " " + c;
    out += ": " + p.description + "\n";
  }
  return out;
}

std::string ParameterSchema::to_markdown() const {
  std::string out = "| parameter | type | default | allowed | description |\n|---|---|---|---|---|\n";
  for (const auto& p : params_) {
    out += "| `" + p.name + "` | " + runtime::to_string(p.type) + " | `" + runtime::to_string(p.default_value) + "` | " +
           constraints(p, ", ") + " | " + p.description + " |\n";
  }
  return out;
}

}  // namespace cornfusion::runtime
