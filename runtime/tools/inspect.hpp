// What `corn topic` and `corn graph` compute from a graph's endpoints, apart from the DDS side:
// plain functions, so they are tested without processes.
#pragma once

#include <cstddef>
#include <deque>
#include <string>
#include <vector>

#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/qos.hpp"

namespace cornfusion::tools {

/// One topic of a graph, from its endpoints.
struct TopicSummary {
  std::string topic;
  std::vector<std::string> types;  ///< sorted; more than one is a conflict
  std::size_t publishers = 0;
  std::size_t subscribers = 0;
  std::vector<runtime::EndpointInfo> endpoints;
};

/// The endpoints grouped by topic, sorted by topic name. Runtime-internal endpoints (owner
/// "(runtime)") count like any other.
std::vector<TopicSummary> summarize_topics(const std::vector<runtime::EndpointInfo>& endpoints);

/// The subscriber QoS that receives from every publisher in `publishers` (their Qos::to_string()
/// texts): best effort if any offers best effort, transient local if all offer it, else reliable
/// volatile; depth 10.
runtime::Qos qos_for(const std::vector<runtime::EndpointInfo>& publishers);

/// Statistics of the periods between messages (`corn topic hz`).
struct PeriodStats {
  std::size_t periods = 0;  ///< how many periods the window holds
  double rate_hz = 0.0;     ///< 1 / mean period; 0 without periods
  double min_s = 0.0;
  double max_s = 0.0;
  double stddev_s = 0.0;    ///< population standard deviation
};
PeriodStats period_stats(const std::deque<double>& periods_s);

/// A component placed by a launch file, for the graph drawing.
struct GraphComponent {
  std::string process;     ///< the launch file's process (a cluster in the drawing)
  std::string name;        ///< fully qualified, as EndpointInfo::owner has it
  std::string class_name;
};

/// A Graphviz dot graph: components (boxes, a cluster per process), an edge publisher ->
/// subscriber labelled with the topic for each pair that meets on a topic. A topic nobody
/// subscribes to ends in a dashed topic node; one nobody publishes starts from a red one. Only
/// local endpoints of known components count.
std::string graph_dot(const std::string& title, const std::vector<GraphComponent>& components,
                      const std::vector<runtime::EndpointInfo>& endpoints);

}  // namespace cornfusion::tools
