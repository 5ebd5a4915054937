// Component classes by name, and the macro that registers one from its shared library.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "cornfusion/runtime/component.hpp"
#include "cornfusion/runtime/parameters.hpp"

namespace cornfusion::runtime {

struct ComponentClass {
  std::string name;              ///< fully qualified C++ name, e.g. "cornfusion::sim::FieldSimulator"
  std::string library;           ///< file it was loaded from ("" = linked in)
  ParameterSchema parameters;    ///< declared parameters
  std::function<std::unique_ptr<Component>(const ComponentContext&)> create;
};

/// The process-wide list of component classes. Libraries add theirs when loaded.
class ComponentRegistry {
 public:
  static ComponentRegistry& instance();
  /// Adds a class; a second class of the same name is refused (false) and noted in errors().
  bool add(ComponentClass c);
  /// Problems found while registering (duplicate names), for the loader to report.
  const std::vector<std::string>& errors() const noexcept { return errors_; }
  const ComponentClass* find(const std::string& name) const;
  std::vector<const ComponentClass*> all() const;
  /// Set by the loader while it dlopens a library, so classes know where they came from.
  void set_loading_library(std::string path);

 private:
  std::vector<std::unique_ptr<ComponentClass>> classes_;
  std::string loading_;
  std::vector<std::string> errors_;
};

namespace detail {
template <typename C, typename = void> struct ParamsOf { using type = NoParams; };
template <typename C> struct ParamsOf<C, std::void_t<typename C::Params>> { using type = typename C::Params; };

/// The factory template behind CORNFUSION_REGISTER_COMPONENT.
template <typename C>
struct Registrar {
  explicit Registrar(const char* name) {
    static_assert(std::is_base_of_v<Component, C>, "a component derives from cornfusion::runtime::Component");
    static_assert(std::is_constructible_v<C, const ComponentContext&>,
                  "a component has a constructor C(const ComponentContext&)");
    ComponentClass c;
    c.name = name;
    c.parameters = ParamBinder<typename ParamsOf<C>::type>().schema();
    c.create = [](const ComponentContext& ctx) -> std::unique_ptr<Component> { return std::make_unique<C>(ctx); };
    ComponentRegistry::instance().add(std::move(c));
  }
};
}  // namespace detail

}  // namespace cornfusion::runtime

#define CORNFUSION_CONCAT_INNER(a, b) a##b
#define CORNFUSION_CONCAT(a, b) CORNFUSION_CONCAT_INNER(a, b)
/// Registers component class C under its fully qualified name when its library is loaded.
/// Contract: C derives from Component, has C(const ComponentContext&), and may declare
/// `using Params = P;` (see parameters.hpp). Use once per class, at namespace scope, in a .cpp.
#define CORNFUSION_REGISTER_COMPONENT(C)                                                  \
  namespace {                                                                            \
  const ::cornfusion::runtime::detail::Registrar<C> CORNFUSION_CONCAT(cornfusion_registrar_, \
                                                                      __LINE__){#C};     \
  }
