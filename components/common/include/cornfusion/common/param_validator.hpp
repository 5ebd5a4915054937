// Runs a parameter aggregate's describe() as a validator: the same declarations the runtime checks launch
// files with, so parameters built in code (a library's Params struct) are held to the same rules. Header-only
// and free of runtime headers: algorithm libraries use it in their validate() functions.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace cornfusion::common {

/// Throws std::invalid_argument "<struct_name>.<field>: why" for the first violated declaration.
template <typename P>
class ParamValidator {
 public:
  ParamValidator(const P& p, const char* struct_name) : p_(p), struct_name_(struct_name) {}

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
      auto one = [&](double x) {
        const bool ok = !std::isfinite(x) ? false
                        : lower           ? (exclusive ? x > b : x >= b)
                                          : (exclusive ? x < b : x <= b);
        if (!ok) {
          owner_.fail(name_, "value " + std::to_string(x) + " must be " +
                                 (lower ? (exclusive ? "> " : ">= ") : (exclusive ? "< " : "<= ")) + std::to_string(b));
        }
      };
      if constexpr (std::is_arithmetic_v<F> && !std::is_same_v<F, bool>) {
        one(static_cast<double>(v_));
      } else if constexpr (std::is_same_v<F, std::vector<double>> || std::is_same_v<F, std::vector<int64_t>>) {
        for (const auto& x : v_) one(static_cast<double>(x));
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
    throw std::invalid_argument(std::string(struct_name_) + "." + key + ": " + why);
  }

 private:
  const P& p_;
  const char* struct_name_;
};

template <typename P>
void validate_params(const P& p, const char* struct_name) {
  ParamValidator<P> v(p, struct_name);
  P::describe(v);
}

}  // namespace cornfusion::common
