#include "cornfusion/runtime/qos.hpp"

#include <stdexcept>

namespace cornfusion::runtime {

Qos Qos::sensor_data() {
  Qos q;
  q.reliability = Reliability::kBestEffort;
  q.depth = 5;
  return q;
}

Qos Qos::reliable() { return Qos{}; }

Qos Qos::latched() {
  Qos q;
  q.depth = 1;
  q.durability = Durability::kTransientLocal;
  return q;
}

Qos Qos::profile(const std::string& name) {
  if (name == "sensor_data") return sensor_data();
  if (name == "reliable" || name == "default") return reliable();
  if (name == "latched") return latched();
  throw std::invalid_argument("unknown QoS profile '" + name + "' (sensor_data, reliable, latched, default)");
}

std::string Qos::to_string() const {
  std::string s = reliability == Reliability::kReliable ? "reliable" : "best_effort";
  s += history == History::kKeepAll ? "/keep_all" : "/keep_last(" + std::to_string(depth) + ")";
  s += durability == Durability::kTransientLocal ? "/transient_local" : "/volatile";
  if (deadline_s) s += "/deadline(" + std::to_string(*deadline_s) + "s)";
  return s;
}

std::string Qos::incompatibility(const Qos& offered, const Qos& requested) {
  if (offered.reliability == Reliability::kBestEffort && requested.reliability == Reliability::kReliable) {
    return "a best_effort publisher cannot serve a reliable subscriber";
  }
  if (offered.durability == Durability::kVolatile && requested.durability == Durability::kTransientLocal) {
    return "a volatile publisher cannot serve a transient_local subscriber";
  }
  if (requested.deadline_s && (!offered.deadline_s || *offered.deadline_s > *requested.deadline_s)) {
    return "the publisher's deadline is longer than the subscriber's";
  }
  return {};
}

}  // namespace cornfusion::runtime
