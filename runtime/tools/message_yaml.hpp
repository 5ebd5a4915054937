// Messages as YAML text, for `corn topic echo`, without reflection: the per-type printers are
// generated at build time from idl/ (gen_message_yaml.py -> message_yaml_gen.{hpp,cpp}); this
// header holds what they share: the style, the scalar and list renderings, the dispatch table.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "cornfusion/runtime/qos.hpp"

namespace cornfusion::tools {

class Probe;

struct YamlStyle {
  /// Sequences and arrays longer than this print their first `max_items` elements, then
  /// "'...'" and the length (ROS 2 echo's --truncate-length). 0 = print everything.
  std::size_t max_items = 32;
};

/// Scalars as YAML: shortest round-trip numbers (1.0, 0.1, .nan, .inf), true/false, strings plain
/// when that reads back as the same string, else quoted.
std::string yaml_bool(bool v);
std::string yaml_int(int64_t v);
std::string yaml_uint(uint64_t v);
std::string yaml_float(float v);
std::string yaml_double(double v);
std::string yaml_string(const std::string& v);

/// "[a, b, c]" of a sequence of scalars, each rendered by `render`; abbreviated per `style`.
template <typename Seq, typename Render>
std::string yaml_flow_list(const Seq& seq, const YamlStyle& style, Render render) {
  std::string out = "[";
  std::size_t i = 0;
  for (const auto& e : seq) {
    if (style.max_items != 0 && i == style.max_items) {
      out += ", '...']  # " + std::to_string(seq.size()) + " items; --full prints all";
      return out;
    }
    if (i++ != 0) out += ", ";
    out += render(e);
  }
  return out + "]";
}

/// Appends a block list of structs to `out`, which ends with "key:": " []\n" when empty, else one
/// "- " item per element (each rendered by `render(element, indent + 2)`); abbreviated per `style`.
template <typename Seq, typename Render>
void yaml_block_list(std::string& out, const Seq& seq, int indent, const YamlStyle& style, Render render) {
  if (seq.size() == 0) {
    out += " []\n";
    return;
  }
  out += "\n";
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  std::size_t i = 0;
  for (const auto& e : seq) {
    if (style.max_items != 0 && i == style.max_items) {
      out += pad + "- '...'  # " + std::to_string(seq.size()) + " items; --full prints all\n";
      return;
    }
    ++i;
    std::string item = render(e, indent + 2);
    // The item's first line starts with indent + 2 spaces: its last two become the "- " marker.
    item.replace(static_cast<std::size_t>(indent), 2, "- ");
    out += item;
  }
}

/// A received message, type-erased (the table entry that subscribed knows its type).
using MessageCallback = std::function<void(const std::shared_ptr<const void>&)>;

/// What `corn topic` can do with one message type without knowing it at compile time.
struct MessageOps {
  /// Subscribes `probe` to `topic` as this type; `callback` gets each message.
  std::function<void(Probe& probe, const std::string& topic, const runtime::Qos& qos, MessageCallback callback)>
      subscribe;
  /// The message (a pointer to this type) as YAML lines.
  std::function<std::string(const void* message, const YamlStyle& style)> to_yaml;
};

/// Every message type of idl/, by ROS name ("sensor_msgs/msg/PointCloud2"). Generated.
const std::map<std::string, MessageOps>& message_ops();

}  // namespace cornfusion::tools
