#include "cornfusion/runtime/registry.hpp"

#include <algorithm>
#include <stdexcept>

namespace cornfusion::runtime {

ComponentRegistry& ComponentRegistry::instance() {
  static ComponentRegistry registry;
  return registry;
}

bool ComponentRegistry::add(ComponentClass c) {
  if (const ComponentClass* existing = find(c.name)) {
    errors_.push_back("component class '" + c.name + "' from '" + loading_ + "' is already registered by '" +
                      existing->library + "'; ignored");
    return false;
  }
  c.library = loading_;
  classes_.push_back(std::make_unique<ComponentClass>(std::move(c)));
  return true;
}

const ComponentClass* ComponentRegistry::find(const std::string& name) const {
  const std::string key = name.rfind("::", 0) == 0 ? name.substr(2) : name;
  for (const auto& c : classes_) {
    if (c->name == key) return c.get();
  }
  return nullptr;
}

std::vector<const ComponentClass*> ComponentRegistry::all() const {
  std::vector<const ComponentClass*> out;
  for (const auto& c : classes_) out.push_back(c.get());
  std::sort(out.begin(), out.end(), [](auto* a, auto* b) { return a->name < b->name; });
  return out;
}

void ComponentRegistry::set_loading_library(std::string path) { loading_ = std::move(path); }

}  // namespace cornfusion::runtime
