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
  const LaunchArgs la = parse_launch_args(args, [](const std::string&) { return false; });
  const std::string& file = la.file;
  load_components();
  const auto launch = load_launch(file, la.overrides);
  if (!launch) return kExitUsage;
  const auto selected = select_processes(*launch, la.processes);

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
