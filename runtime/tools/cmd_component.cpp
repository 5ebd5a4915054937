// `corn component list [--params | --markdown [CLASS]]`: the component classes the libraries on the search
// path register; --markdown prints each class's parameter table for the docs.
#include <algorithm>
#include <iostream>

#include "cli.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "cornfusion/runtime/registry.hpp"

namespace cornfusion::tools {

int cmd_component(Args& args) {
  if (args.done()) throw UsageError("which component command? (list)");
  const std::string what = args.next();
  if (what != "list") throw UsageError("unknown component command '" + what + "' (list)");
  bool params = false;
  bool markdown = false;
  std::string only;
  while (!args.done()) {
    const std::string a = args.next();
    if (a == "--params") {
      params = true;
    } else if (a == "--markdown") {
      markdown = true;
    } else if (markdown && only.empty() && !is_option(a)) {
      only = a;
    } else {
      throw UsageError("unexpected '" + a + "'");
    }
  }
  load_components();
  const auto classes = runtime::ComponentRegistry::instance().all();
  if (classes.empty()) {
    std::cerr << "corn: no component classes found; searched:";
    for (const std::string& d : runtime::component_search_path()) std::cerr << " " << d;
    std::cerr << " (set CORNFUSION_COMPONENT_PATH to add directories)\n";
    return kExitFailure;
  }
  if (markdown) {
    bool found = false;
    for (const auto* c : classes) {
      if (!only.empty() && c->name != only) continue;
      found = true;
      std::cout << "### " << c->name << "\n\n" << c->parameters.to_markdown() << "\n";
    }
    if (!found) {
      std::cerr << "corn: no component class '" << only << "'\n";
      return kExitFailure;
    }
    return kExitOk;
  }
  std::size_t width = 0;
  for (const auto* c : classes) width = std::max(width, c->name.size());
  for (const auto* c : classes) {
    std::cout << c->name << std::string(width - c->name.size() + 2, ' ')
              << (c->library.empty() ? std::string("(linked in)") : c->library) << "\n";
    if (params) std::cout << c->parameters.to_text();
  }
  return kExitOk;
}

}  // namespace cornfusion::tools
