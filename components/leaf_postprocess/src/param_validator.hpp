// Runs a parameter aggregate's describe() as a validator, so a stage built in code is held to the
// same declarations the runtime checks launch files with. Private to this library.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace cornfusion::leaf_postprocess::detail {

template <typename P>
class ParamValidator {
 public:
  ParamValidator(const P& p, const char* struct_name) : p_(p), struct_(struct_name) {}

  template <typename F>
  class Field {
   public:
    Field(const ParamValidator& owner, const char* name, const F& v) : owner_(owner), name_(name), v_(v) {}
    Field& range(double lo, double hi) { return bound(lo, false, true).bound(hi, false, false); }
    Field& min(double lo) { return bound(lo, false, true); }
    Field& max(double hi) { return bound(hi, false, false); }
    Field& greater_than(double lo) { return bound(lo, true, true); }
    Field& less_than(double hi) { return bound(hi, true, false); }
    Field& choices(const std::vector<std::string>& c) {
      if constexpr (std::is_same_v<F, std::string>) {
        if (std::find(c.begin(), c.end(), v_) == c.end()) owner_.fail(name_, "\"" + v_ + "\" is not one of the allowed values");
      }
      return *this;
    }

   private:
    Field& bound(double b, bool exclusive, bool lower) {
      if constexpr (std::is_arithmetic_v<F> && !std::is_same_v<F, bool>) {
        const double x = static_cast<double>(v_);
        const bool ok = std::isfinite(x) && (lower ? (exclusive ? x > b : x >= b) : (exclusive ? x < b : x <= b));
        if (!ok) {
          owner_.fail(name_, "value " + std::to_string(x) + " must be " +
                                 (lower ? (exclusive ? "> " : ">= ") : (exclusive ? "< " : "<= ")) + std::to_string(b));
        }
      }
      return *this;
    }
    const ParamValidator& owner_;
    const char* name_;
    const F& v_;
  };

  template <typename F>
  Field<F> field(const char* name, F P::*member, const char* /*description*/) {
    return Field<F>(*this, name, p_.*member);
  }
  template <typename Fn>
  void check(const char* key, Fn fn) {
    if (const std::string why = fn(p_); !why.empty()) fail(key, why);
  }
  [[noreturn]] void fail(const char* key, const std::string& why) const {
    throw std::invalid_argument(std::string(struct_) + "." + key + ": " + why);
  }

 private:
  const P& p_;
  const char* struct_;
};

/// @throws std::invalid_argument "Struct.field: why" for the first declaration `p` violates.
template <typename P>
void validate_params(const P& p, const char* struct_name) {
  ParamValidator<P> v(p, struct_name);
  P::describe(v);
}

}  // namespace cornfusion::leaf_postprocess::detail
