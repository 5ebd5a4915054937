// The CLI's own component: `corn topic echo / hz` subscribe through it to a type chosen at run
// time (Component::subscribe is protected, and typed; message_ops() supplies the type).
#pragma once

#include <memory>
#include <string>
#include <utility>

#include "cornfusion/runtime/component.hpp"
#include "message_yaml.hpp"

namespace cornfusion::tools {

class Probe : public runtime::Component {
 public:
  explicit Probe(const runtime::ComponentContext& context) : Component(context) {}

  /// Subscribes to `topic` as message type T; `callback` gets each message type-erased.
  template <typename T>
  void subscribe_erased(const std::string& topic, const runtime::Qos& qos, MessageCallback callback) {
    subscribe<T>(topic, qos, [cb = std::move(callback)](std::shared_ptr<const T> m) {
      cb(std::static_pointer_cast<const void>(m));
    });
  }
};

}  // namespace cornfusion::tools
