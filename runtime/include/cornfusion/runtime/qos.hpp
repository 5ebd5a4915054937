// Quality of service of a topic endpoint, with the named profiles launch files use.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

namespace cornfusion::runtime {

struct Qos {
  enum class Reliability { kReliable, kBestEffort };
  enum class History { kKeepLast, kKeepAll };
  enum class Durability { kVolatile, kTransientLocal };

  Reliability reliability = Reliability::kReliable;
  History history = History::kKeepLast;
  std::size_t depth = 10;  ///< keep-last depth; also the bound of a local subscriber's queue
  Durability durability = Durability::kVolatile;
  std::optional<double> deadline_s;  ///< expected maximum period between samples (reported when missed)

  /// Best effort, keep last 5, volatile: camera and LiDAR streams (ROS's SensorDataQoS).
  static Qos sensor_data();
  /// Reliable, keep last 10, volatile (ROS's default).
  static Qos reliable();
  /// Reliable, keep last 1, transient local: late joiners get the last sample (/tf_static).
  static Qos latched();
  /// A profile by name: "sensor_data", "reliable", "latched" (also "default" = reliable).
  /// @throws std::invalid_argument for another name.
  static Qos profile(const std::string& name);

  /// "reliable/keep_last(10)/volatile" — for logs and `corn topic info`.
  std::string to_string() const;

  /// Whether a reader with `requested` can receive from a writer offering `offered` (DDS rules:
  /// a best-effort writer cannot serve a reliable reader; volatile cannot serve transient-local;
  /// a writer's deadline must be at most the reader's). Empty if compatible, else the reason.
  static std::string incompatibility(const Qos& offered, const Qos& requested);

  bool operator==(const Qos& o) const {
    return reliability == o.reliability && history == o.history && depth == o.depth &&
           durability == o.durability && deadline_s == o.deadline_s;
  }
};

}  // namespace cornfusion::runtime
