// `corn graph FILE [name:=value ...] [--process NAME ...]`: the launch file's graph as Graphviz dot.
// Topic names exist only once components are constructed (namespaces, remaps, code), so every
// component is constructed in one container without DDS and without spinning.
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli.hpp"
#include "cornfusion/runtime/container.hpp"
#include "inspect.hpp"

namespace cornfusion::tools {

int cmd_graph(Args& args) {
  std::string file;
  std::vector<std::string> overrides;
  std::vector<std::string> processes;
  while (!args.done()) {
    const std::string a = args.next();
    if (a == "--process") {
      processes.push_back(args.value(a));
    } else if (is_option(a)) {
      throw UsageError("unknown option '" + a + "'");
    } else if (is_override(a)) {
      overrides.push_back(a);
    } else if (file.empty()) {
      file = a;
    } else {
      throw UsageError("one launch file, not '" + file + "' and '" + a + "'");
    }
  }
  if (file.empty()) throw UsageError("which launch file?");
  load_components();
  const auto launch = load_launch(file, overrides);
  if (!launch) return kExitUsage;
  const auto selected = select_processes(*launch, processes);

  runtime::ContainerOptions options = merged_options(selected);
  options.dds.enabled = false;
  options.use_sim_time = false;
  options.diagnostics_period_s = 0.0;
  std::vector<GraphComponent> nodes;
  std::vector<runtime::EndpointInfo> endpoints;
  {
    runtime::Container container(options);
    for (const auto* p : selected) {
      for (const runtime::LaunchComponent& c : p->components) {
        try {
          const runtime::Component& made = container.add(c.class_name, c.options);
          nodes.push_back({p->name, made.name(), c.class_name});
        } catch (const std::exception& e) {
          std::cerr << c.file << ":" << c.line << ":" << c.column << ": cannot create component '" << c.options.name
                    << "' (" << c.class_name << "): " << e.what() << "\n";
          return kExitFailure;
        }
      }
    }
    endpoints = container.endpoints();
  }
  std::cout << graph_dot(std::filesystem::path(file).stem().string(), nodes, endpoints);
  return kExitOk;
}

}  // namespace cornfusion::tools
