#include "cornfusion/recording/ros2_bag.hpp"

#include <cstdlib>
#include <sstream>

namespace cornfusion::recording {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

}  // namespace

std::string offered_qos_profiles_yaml(const std::vector<QosProfile>& profiles) {
  if (profiles.empty()) return "[]";
  const char* unset = "\n    sec: 9223372036\n    nsec: 854775807";
  std::ostringstream os;
  for (std::size_t i = 0; i < profiles.size(); ++i) {
    const QosProfile& p = profiles[i];
    if (i) os << "\n";
    os << "- history: " << (p.keep_all ? 2 : 1) << "\n  depth: " << p.depth << "\n  reliability: " << (p.reliable ? 1 : 2)
       << "\n  durability: " << (p.transient_local ? 1 : 2) << "\n  deadline:" << unset << "\n  lifespan:" << unset
       << "\n  liveliness: 1\n  liveliness_lease_duration:" << unset << "\n  avoid_ros_namespace_conventions: false";
  }
  return os.str();
}

std::optional<std::vector<QosProfile>> parse_offered_qos_profiles(const std::string& yaml) {
  std::vector<QosProfile> out;
  if (trim(yaml) == "[]") return out;
  std::istringstream in(yaml);
  std::string line;
  while (std::getline(in, line)) {
    std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (t.rfind("- ", 0) == 0 || t == "-") {
      out.emplace_back();
      t = trim(t.substr(1));
      if (t.empty()) continue;
    }
    if (out.empty()) return std::nullopt;  // a key before the first list item: not a list of profiles
    const auto colon = t.find(':');
    if (colon == std::string::npos) return std::nullopt;
    const std::string key = trim(t.substr(0, colon));
    const std::string value = trim(t.substr(colon + 1));
    if (value.empty()) continue;  // a nested map (deadline: ...) follows
    char* end = nullptr;
    const long long v = std::strtoll(value.c_str(), &end, 10);
    const bool number = end && *end == '\0';
    QosProfile& p = out.back();
    if (key == "history" && number) {
      p.keep_all = v == 2;
    } else if (key == "depth" && number && v >= 0) {
      p.depth = static_cast<uint32_t>(v);
    } else if (key == "reliability" && number) {
      p.reliable = v != 2;
    } else if (key == "durability" && number) {
      p.transient_local = v == 1;
    }
  }
  if (out.empty()) return std::nullopt;
  return out;
}

QosProfile qos_from_text(const std::string& text) {
  QosProfile p;
  p.reliable = text.find("best_effort") == std::string::npos;
  p.transient_local = text.find("transient_local") != std::string::npos;
  p.keep_all = text.find("keep_all") != std::string::npos;
  const auto k = text.find("keep_last(");
  if (k != std::string::npos) p.depth = static_cast<uint32_t>(std::strtoul(text.c_str() + k + 10, nullptr, 10));
  return p;
}

}  // namespace cornfusion::recording
