// Lets a library's parameter struct declare its fields on the binder of a component's parameter struct that
// derives from it (the component's parameters = the library's, same names and constraints, plus the wiring):
//
//   struct MyStageParams : LibraryParams {
//     std::string input_topic = "/in";
//     template <typename B> static void describe(B& p) {
//       common::describe_base<MyStageParams, LibraryParams>(p);
//       p.field("input_topic", &MyStageParams::input_topic, "...");
//     }
//   };
//
// Works with the runtime's ParamBinder and with common::ParamValidator (both take member pointers of the
// derived struct). Header-only, no runtime headers.
#pragma once

namespace cornfusion::common {

template <typename Derived, typename Base, typename B>
struct BaseBinder {
  B& b;
  template <typename F>
  auto field(const char* name, F Base::*member, const char* description) {
    return b.field(name, static_cast<F Derived::*>(member), description);
  }
  template <typename Fn>
  void check(const char* key, Fn fn) {
    b.check(key, [fn](const Derived& d) { return fn(static_cast<const Base&>(d)); });
  }
};

/// Runs Base::describe() on binder `b` of Derived.
template <typename Derived, typename Base, typename B>
void describe_base(B& b) {
  BaseBinder<Derived, Base, B> base{b};
  Base::describe(base);
}

}  // namespace cornfusion::common
