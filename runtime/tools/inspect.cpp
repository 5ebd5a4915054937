#include "inspect.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace cornfusion::tools {

std::vector<TopicSummary> summarize_topics(const std::vector<runtime::EndpointInfo>& endpoints) {
  std::map<std::string, TopicSummary> by_topic;
  std::map<std::string, std::set<std::string>> types;
  for (const runtime::EndpointInfo& e : endpoints) {
    TopicSummary& t = by_topic[e.topic];
    t.topic = e.topic;
    (e.is_publisher ? t.publishers : t.subscribers) += 1;
    t.endpoints.push_back(e);
    types[e.topic].insert(e.type);
  }
  std::vector<TopicSummary> out;
  for (auto& [name, t] : by_topic) {
    t.types.assign(types[name].begin(), types[name].end());
    out.push_back(std::move(t));
  }
  return out;
}

runtime::Qos qos_for(const std::vector<runtime::EndpointInfo>& publishers) {
  runtime::Qos q = runtime::Qos::reliable();
  bool all_latched = !publishers.empty();
  for (const runtime::EndpointInfo& p : publishers) {
    if (p.qos.find("best_effort") != std::string::npos) q.reliability = runtime::Qos::Reliability::kBestEffort;
    if (p.qos.find("transient_local") == std::string::npos) all_latched = false;
  }
  if (all_latched) q.durability = runtime::Qos::Durability::kTransientLocal;
  return q;
}

PeriodStats period_stats(const std::deque<double>& periods_s) {
  PeriodStats s;
  s.periods = periods_s.size();
  if (periods_s.empty()) return s;
  double sum = 0.0;
  s.min_s = periods_s.front();
  s.max_s = periods_s.front();
  for (double p : periods_s) {
    sum += p;
    s.min_s = std::min(s.min_s, p);
    s.max_s = std::max(s.max_s, p);
  }
  const double mean = sum / static_cast<double>(periods_s.size());
  double var = 0.0;
  for (double p : periods_s) var += (p - mean) * (p - mean);
  s.stddev_s = std::sqrt(var / static_cast<double>(periods_s.size()));
  s.rate_hz = mean > 0.0 ? 1.0 / mean : 0.0;
  return s;
}

namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::string graph_dot(const std::string& title, const std::vector<GraphComponent>& components,
                      const std::vector<runtime::EndpointInfo>& endpoints) {
  std::string out = "digraph " + quoted(title) + " {\n";
  out += "  rankdir=LR;\n  node [shape=box, style=rounded, fontname=\"Helvetica\"];\n";
  out += "  edge [fontname=\"Helvetica\", fontsize=10];\n";

  std::vector<std::string> processes;
  std::set<std::string> known;
  for (const GraphComponent& c : components) {
    if (std::find(processes.begin(), processes.end(), c.process) == processes.end()) processes.push_back(c.process);
    known.insert(c.name);
  }
  for (std::size_t i = 0; i < processes.size(); ++i) {
    out += "  subgraph " + quoted("cluster_" + processes[i]) + " {\n";
    out += "    label=" + quoted(processes[i]) + ";\n    style=dashed;\n";
    for (const GraphComponent& c : components) {
      if (c.process != processes[i]) continue;
      out += "    " + quoted(c.name) + " [label=" + quoted(c.name + "\n" + c.class_name) + "];\n";
    }
    out += "  }\n";
  }

  for (const TopicSummary& t : summarize_topics(endpoints)) {
    std::vector<std::string> pubs;
    std::vector<std::string> subs;
    for (const runtime::EndpointInfo& e : t.endpoints) {
      if (!e.local || known.count(e.owner) == 0) continue;
      std::vector<std::string>& list = e.is_publisher ? pubs : subs;
      if (std::find(list.begin(), list.end(), e.owner) == list.end()) list.push_back(e.owner);
    }
    if (pubs.empty() && subs.empty()) continue;
    std::string types;
    for (const std::string& ty : t.types) types += (types.empty() ? "" : " vs ") + ty;
    const bool conflict = t.types.size() > 1;
    const std::string attrs = "label=" + quoted(t.topic) + ", tooltip=" + quoted(types) +
                              (conflict ? std::string(", color=red, fontcolor=red") : std::string());
    const std::string topic_node = quoted("topic:" + t.topic);
    if (subs.empty() || pubs.empty()) {
      out += "  " + topic_node + " [label=" + quoted(t.topic + "\n" + types) + ", shape=plaintext" +
             (pubs.empty() ? std::string(", fontcolor=red") : std::string()) + "];\n";
    }
    if (subs.empty()) {
      for (const std::string& p : pubs) out += "  " + quoted(p) + " -> " + topic_node + " [style=dashed];\n";
      continue;
    }
    if (pubs.empty()) {  // an input nobody publishes
      for (const std::string& s : subs) out += "  " + topic_node + " -> " + quoted(s) + " [color=red];\n";
      continue;
    }
    for (const std::string& p : pubs) {
      for (const std::string& s : subs) out += "  " + quoted(p) + " -> " + quoted(s) + " [" + attrs + "];\n";
    }
  }
  return out + "}\n";
}

}  // namespace cornfusion::tools
