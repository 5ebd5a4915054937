// Typed, declared component parameters.
//
// A component's parameters are a plain aggregate with defaulted, unit-annotated fields and a
// static describe() that names each field once, with a description and constraints:
//
//   struct RangingParams {
//     double alpha_m = 0.05;
//     std::string mode = "fused";
//     static void describe(ParamBinder<RangingParams>& p) {
//       p.field("alpha_m", &RangingParams::alpha_m, "alpha-shape radius [m]").range(0.001, 1.0);
//       p.field("mode", &RangingParams::mode, "which points to range").choices({"fused", "lidar", "depth"});
//     }
//   };
//
// From that the runtime lists the parameters (`corn component list --params`, docs tables),
// rejects unknown keys and wrong types in launch files before anything starts, and builds the
// aggregate for the component (Component::params<P>()).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace cornfusion::runtime {

enum class ParamType { kBool, kInt, kDouble, kString, kIntList, kDoubleList, kStringList };

/// "bool", "int", "double", "string", "int[]", "double[]", "string[]".
const char* to_string(ParamType type) noexcept;

using ParamValue = std::variant<bool, int64_t, double, std::string, std::vector<int64_t>, std::vector<double>,
                                std::vector<std::string>>;

/// The ParamType a value holds.
ParamType type_of(const ParamValue& value) noexcept;
/// A readable rendering ("0.5", "\"fused\"", "[1, 2]").
std::string to_string(const ParamValue& value);

struct ParamDescriptor {
  std::string name;
  ParamType type = ParamType::kDouble;
  ParamValue default_value;
  std::string description;
  std::optional<double> min;          ///< numbers (each element of number lists): bound
  std::optional<double> max;
  bool min_exclusive = false;         ///< min itself is not allowed (e.g. a spacing > 0)
  bool max_exclusive = false;         ///< max itself is not allowed (e.g. a field of view < 180)
  std::vector<std::string> choices;   ///< strings (each element of string lists): allowed values

  /// Empty if `value` has this type and meets the constraints, else why not.
  std::string check(const ParamValue& value) const;
};

/// Parameter values by name, typed and validated against a schema.
using ParamValues = std::vector<std::pair<std::string, ParamValue>>;

/// A constraint over several parameters (e.g. a range's max >= its min). `key` is the parameter the
/// message is about: the launch loader reports a failure at the place that parameter is set.
struct ParamCheck {
  std::string key;
  /// Empty if the values (defaults where not given) pass, else why not.
  std::function<std::string(const ParamValues&)> check;
};

/// The declared parameters of one component class, in declaration order.
class ParameterSchema {
 public:
  const std::vector<ParamDescriptor>& params() const noexcept { return params_; }
  const ParamDescriptor* find(const std::string& name) const noexcept;
  /// @throws std::logic_error on a duplicate name.
  ParamDescriptor& add(ParamDescriptor descriptor);
  /// "name (type, default X): description [range]" lines, for error messages and the CLI.
  std::string to_text() const;
  /// A Markdown table (name | type | default | constraints | description), for docs.
  std::string to_markdown() const;

  /// Cross-parameter checks, in declaration order.
  const std::vector<ParamCheck>& checks() const noexcept { return checks_; }
  void add_check(ParamCheck check) { checks_.push_back(std::move(check)); }
  /// The first failing check over `values` as (key, why), or nullopt if all pass.
  std::optional<std::pair<std::string, std::string>> first_failure(const ParamValues& values) const;

 private:
  std::vector<ParamDescriptor> params_;
  std::vector<ParamCheck> checks_;
};

namespace detail {
template <typename F> struct ParamTypeOf;
template <> struct ParamTypeOf<bool> { static constexpr ParamType value = ParamType::kBool; };
template <> struct ParamTypeOf<int64_t> { static constexpr ParamType value = ParamType::kInt; };
template <> struct ParamTypeOf<int> { static constexpr ParamType value = ParamType::kInt; };
template <> struct ParamTypeOf<uint32_t> { static constexpr ParamType value = ParamType::kInt; };
template <> struct ParamTypeOf<double> { static constexpr ParamType value = ParamType::kDouble; };
template <> struct ParamTypeOf<std::string> { static constexpr ParamType value = ParamType::kString; };
template <> struct ParamTypeOf<std::vector<int64_t>> { static constexpr ParamType value = ParamType::kIntList; };
template <> struct ParamTypeOf<std::vector<double>> { static constexpr ParamType value = ParamType::kDoubleList; };
template <> struct ParamTypeOf<std::vector<std::string>> { static constexpr ParamType value = ParamType::kStringList; };

template <typename F> ParamValue to_value(const F& f) {
  if constexpr (std::is_same_v<F, int> || std::is_same_v<F, uint32_t>) return static_cast<int64_t>(f);
  else return f;
}
template <typename F> F from_value(const ParamValue& v) {
  if constexpr (std::is_same_v<F, int> || std::is_same_v<F, uint32_t>) return static_cast<F>(std::get<int64_t>(v));
  else return std::get<F>(v);
}
}  // namespace detail

/// Binds the fields of a parameter aggregate P to names (see the file comment).
template <typename P>
class ParamBinder {
 public:
  /// Constraint setters for the field just declared.
  class Field {
   public:
    explicit Field(ParamDescriptor& d) : d_(d) {}
    /// Inclusive bounds [min, max].
    Field& range(double min, double max) { d_.min = min; d_.max = max; return *this; }
    Field& min(double v) { d_.min = v; return *this; }
    Field& max(double v) { d_.max = v; return *this; }
    /// Exclusive bounds: (v, ...) and (..., v).
    Field& greater_than(double v) { d_.min = v; d_.min_exclusive = true; return *this; }
    Field& less_than(double v) { d_.max = v; d_.max_exclusive = true; return *this; }
    Field& choices(std::vector<std::string> c) { d_.choices = std::move(c); return *this; }
   private:
    ParamDescriptor& d_;
  };

  ParamBinder() { P::describe(*this); }

  template <typename F>
  Field field(const char* name, F P::*member, const char* description) {
    ParamDescriptor d;
    d.name = name;
    d.type = detail::ParamTypeOf<F>::value;
    d.default_value = detail::to_value(defaults_.*member);
    d.description = description;
    setters_.emplace_back(name, [member](P& p, const ParamValue& v) { p.*member = detail::from_value<F>(v); });
    return Field(schema_.add(std::move(d)));
  }

  /// A constraint over several fields, reported at parameter `key`: `fn(p)` returns "" if the
  /// aggregate `p` (defaults overridden by the given values) is fine, else why not, e.g.
  ///   p.check("max_m", [](const P& v) { return v.max_m >= v.min_m ? "" : "must be >= min_m"; });
  template <typename F>
  void check(const char* key, F fn) {
    schema_.add_check(ParamCheck{key, [fn](const ParamValues& values) -> std::string {
                                   static const ParamBinder<P> binder;
                                   return fn(binder.build_unchecked(values));
                                 }});
  }

  const ParameterSchema& schema() const noexcept { return schema_; }

  /// P with defaults, overridden by `values` (names must be declared, values already validated),
  /// then the cross-field checks.
  /// @throws std::invalid_argument for an undeclared name, a value that fails check(), or a failing
  ///         cross-field check ("parameter 'key': why").
  P build(const ParamValues& values) const {
    P p = build_unchecked(values);
    if (auto failure = schema_.first_failure(values)) {
      throw std::invalid_argument("parameter '" + failure->first + "': " + failure->second);
    }
    return p;
  }

  /// build() without the cross-field checks.
  P build_unchecked(const ParamValues& values) const {
    P p{};
    for (const auto& [name, value] : values) {
      const ParamDescriptor* d = schema_.find(name);
      if (!d) throw std::invalid_argument("unknown parameter '" + name + "'");
      if (const std::string why = d->check(value); !why.empty()) {
        throw std::invalid_argument("parameter '" + name + "': " + why);
      }
      for (const auto& [n, set] : setters_) {
        if (n == name) set(p, value);
      }
    }
    return p;
  }

 private:
  P defaults_{};
  ParameterSchema schema_;
  std::vector<std::pair<std::string, std::function<void(P&, const ParamValue&)>>> setters_;
};

/// The parameters of a component without any.
struct NoParams {
  static void describe(ParamBinder<NoParams>&) {}
};

}  // namespace cornfusion::runtime
