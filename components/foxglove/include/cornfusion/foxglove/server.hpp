// A Foxglove WebSocket server (protocol.hpp) on websocketpp + standalone asio, one I/O thread.
// Channels are advertised to every client (new ones get them on connect); clients subscribe and
// unsubscribe; send_message() hands a message to every subscription of its channel without blocking:
// each client has a bounded queue (bytes not yet written to its socket), and a message that does not fit
// is dropped for that client and counted. A slow or stalled client never slows the caller.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cornfusion/foxglove/protocol.hpp"

namespace cornfusion::foxglove {

struct ServerOptions {
  std::string address = "127.0.0.1";     ///< bind address (localhost by default; "0.0.0.0" = every interface)
  uint16_t port = 8765;                  ///< 0 = any free port (see Server::port())
  std::string name = "cornfusion";       ///< serverInfo name
  std::vector<std::string> capabilities; ///< e.g. {"time"}
  std::size_t max_client_queue_bytes = 8u << 20;  ///< per client
};

struct ServerStats {
  uint64_t clients = 0;          ///< connected now
  uint64_t sent = 0;             ///< message frames queued to a client's socket
  uint64_t dropped = 0;          ///< message frames dropped because a client's queue was full
  uint64_t bad_client_messages = 0;  ///< client texts that are not valid operations
};

class Server {
 public:
  /// Listens on address:port and starts the I/O thread. @throws std::runtime_error if it cannot listen.
  explicit Server(ServerOptions options);
  /// Closes every connection, stops the thread.
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// The port listened on (the one chosen when options.port was 0).
  uint16_t port() const noexcept;

  /// Adds channels (ids unique, chosen by the caller) and advertises them to every client.
  void advertise(const std::vector<ChannelInfo>& channels);
  /// Whether any client subscribes to the channel now (cheap; any thread).
  bool has_subscribers(uint32_t channel_id) const;
  /// Queues the message to every subscription of the channel. Any thread; never blocks.
  void send_message(uint32_t channel_id, uint64_t timestamp_ns, std::shared_ptr<const std::vector<uint8_t>> payload);
  /// Sends a Time frame to every client (the "time" capability). Any thread; never blocks.
  void send_time(uint64_t timestamp_ns);

  ServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cornfusion::foxglove
