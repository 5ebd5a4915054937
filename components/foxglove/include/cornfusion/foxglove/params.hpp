// Parameters of the Foxglove bridge component (component.cpp).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cornfusion::foxglove {

/// cornfusion::foxglove::Bridge: the graph's topics live in Foxglove (Studio / app) over the Foxglove
/// WebSocket protocol, CDR messages with ros2msg schemas (docs/recording.md).
struct BridgeParams {
  std::string address = "127.0.0.1";   ///< bind address: localhost only by default
  int64_t port = 8765;                 ///< TCP port (0 = any free one, logged)
  std::vector<std::string> topics;     ///< topics offered (empty = every topic that has a publisher)
  std::vector<std::string> exclude;    ///< topics never offered
  int64_t max_client_queue_kb = 8192;  ///< [KiB] per client; a message that does not fit is dropped for it
  double discovery_period_s = 0.2;     ///< [s, wall] how often new publishers are looked for
  double time_period_s = 0.05;         ///< [s, wall] Time frames under sim time (capability "time")

  template <typename B>
  static void describe(B& p) {
    using P = BridgeParams;
    p.field("address", &P::address, "bind address (127.0.0.1: this machine only; 0.0.0.0: every interface)");
    p.field("port", &P::port, "TCP port (0 = any free port)").range(0, 65535);
    p.field("topics", &P::topics, "topics offered (empty = every topic that has a publisher)");
    p.field("exclude", &P::exclude, "topics never offered");
    p.field("max_client_queue_kb", &P::max_client_queue_kb, "per-client send queue [KiB]; beyond it messages drop")
        .range(1, 1 << 22);
    p.field("discovery_period_s", &P::discovery_period_s, "how often new publishers are looked for [s, wall]")
        .range(0.01, 60.0);
    p.field("time_period_s", &P::time_period_s, "Time frames under sim time [s, wall]").range(0.001, 10.0);
  }
};

}  // namespace cornfusion::foxglove
