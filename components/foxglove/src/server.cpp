// websocketpp (header-only) on standalone asio (ASIO_STANDALONE, set by CMake). Every websocketpp call
// runs on the I/O thread: other threads post work to it, so the graph's threads never wait on a socket.
#include "cornfusion/foxglove/server.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace cornfusion::foxglove {
namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;

}  // namespace

struct Server::Impl {
  struct Client {
    std::map<uint32_t, uint32_t> subscriptions;  // subscription id -> channel id
  };

  explicit Impl(ServerOptions opts) : o(std::move(opts)) {}

  ServerOptions o;
  WsServer ws;
  std::thread thread;
  uint16_t port = 0;
  mutable std::mutex mutex;  // channels, clients, subscribers
  std::condition_variable closed;
  std::map<uint32_t, ChannelInfo> channels;
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;
  std::map<uint32_t, int> subscribers;  // channel -> subscriptions to it
  std::atomic<uint64_t> sent{0}, dropped{0}, bad{0};
  std::atomic<std::size_t> posted{0};  // bytes handed to the I/O thread and not yet handled there

  void send_text(Hdl h, const std::string& text) {
    websocketpp::lib::error_code ec;
    ws.send(h, text, websocketpp::frame::opcode::text, ec);
  }

  void on_open(Hdl h) {
    std::vector<ChannelInfo> all;
    {
      std::lock_guard<std::mutex> lock(mutex);
      clients[h];
      for (const auto& [id, c] : channels) all.push_back(c);
    }
    send_text(h, server_info_json(o.name, o.capabilities, std::to_string(std::chrono::system_clock::now().time_since_epoch().count())));
    if (!all.empty()) send_text(h, advertise_json(all));
  }

  void on_close(Hdl h) {
    std::lock_guard<std::mutex> lock(mutex);
    const auto it = clients.find(h);
    if (it == clients.end()) return;
    for (const auto& [sub, ch] : it->second.subscriptions) --subscribers[ch];
    clients.erase(it);
    closed.notify_all();
  }

  void on_message(Hdl h, WsServer::message_ptr msg) {
    if (msg->get_opcode() != websocketpp::frame::opcode::text) {
      ++bad;  // clients send no binary we support (client publish is not offered)
      send_text(h, status_json(2, "binary client messages are not supported by this server"));
      return;
    }
    ClientOp op;
    try {
      op = parse_client_op(msg->get_payload());
    } catch (const std::invalid_argument& e) {
      ++bad;
      send_text(h, status_json(2, std::string("bad message: ") + e.what()));
      return;
    }
    std::string problem;
    {
      std::lock_guard<std::mutex> lock(mutex);
      const auto it = clients.find(h);
      if (it == clients.end()) return;
      Client& c = it->second;
      if (op.kind == ClientOp::Kind::kSubscribe) {
        for (const auto& [sub, ch] : op.subscribe) {
          if (!channels.count(ch)) {
            problem += "no channel " + std::to_string(ch) + "; ";
          } else if (c.subscriptions.count(sub)) {
            problem += "subscription id " + std::to_string(sub) + " is in use; ";
          } else {
            c.subscriptions[sub] = ch;
            ++subscribers[ch];
          }
        }
      } else if (op.kind == ClientOp::Kind::kUnsubscribe) {
        for (uint32_t sub : op.unsubscribe) {
          const auto s = c.subscriptions.find(sub);
          if (s == c.subscriptions.end()) continue;
          --subscribers[s->second];
          c.subscriptions.erase(s);
        }
      } else {
        problem = "operation '" + op.op + "' is not supported";
      }
    }
    if (!problem.empty()) {
      ++bad;
      send_text(h, status_json(1, problem));
    }
  }

  /// On the I/O thread: one frame per subscription of the channel, unless the client's queue is full.
  void deliver(uint32_t channel, uint64_t t, const std::vector<uint8_t>& payload) {
    std::vector<std::pair<Hdl, uint32_t>> targets;
    {
      std::lock_guard<std::mutex> lock(mutex);
      for (const auto& [h, c] : clients) {
        for (const auto& [sub, ch] : c.subscriptions) {
          if (ch == channel) targets.emplace_back(h, sub);
        }
      }
    }
    for (const auto& [h, sub] : targets) {
      websocketpp::lib::error_code ec;
      const auto con = ws.get_con_from_hdl(h, ec);
      if (ec || !con) continue;
      if (con->get_buffered_amount() + payload.size() + 13 > o.max_client_queue_bytes) {
        ++dropped;
        continue;
      }
      const auto frame = message_data_frame(sub, t, payload.data(), payload.size());
      con->send(frame.data(), frame.size(), websocketpp::frame::opcode::binary);
      ++sent;
    }
  }
};

Server::Server(ServerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {
  Impl& m = *impl_;
  m.ws.clear_access_channels(websocketpp::log::alevel::all);
  m.ws.clear_error_channels(websocketpp::log::elevel::all);
  m.ws.init_asio();
  m.ws.set_reuse_addr(true);
  m.ws.set_close_handshake_timeout(500);
  m.ws.set_validate_handler([&m](Hdl h) {
    const auto con = m.ws.get_con_from_hdl(h);
    for (const std::string& p : con->get_requested_subprotocols()) {
      if (p == kSubprotocol) {
        con->select_subprotocol(kSubprotocol);
        return true;
      }
    }
    return false;  // the Foxglove subprotocol only
  });
  m.ws.set_open_handler([&m](Hdl h) { m.on_open(h); });
  m.ws.set_close_handler([&m](Hdl h) { m.on_close(h); });
  m.ws.set_fail_handler([&m](Hdl h) { m.on_close(h); });
  m.ws.set_message_handler([&m](Hdl h, WsServer::message_ptr msg) { m.on_message(h, std::move(msg)); });
  try {
    asio::error_code ec;
    const auto address = asio::ip::make_address(m.o.address, ec);
    if (ec) throw std::runtime_error("'" + m.o.address + "' is not an IP address");
    m.ws.listen(asio::ip::tcp::endpoint(address, m.o.port));
    m.ws.start_accept();
    m.port = m.ws.get_local_endpoint(ec).port();
  } catch (const websocketpp::exception& e) {
    throw std::runtime_error("cannot listen on " + m.o.address + ":" + std::to_string(m.o.port) + ": " + e.what());
  }
  m.thread = std::thread([&m] { m.ws.run(); });
}

Server::~Server() {
  Impl& m = *impl_;
  asio::post(m.ws.get_io_service(), [&m] {
    websocketpp::lib::error_code ec;
    m.ws.stop_listening(ec);
    std::vector<Hdl> all;
    {
      std::lock_guard<std::mutex> lock(m.mutex);
      for (const auto& [h, c] : m.clients) all.push_back(h);
    }
    for (const Hdl& h : all) m.ws.close(h, websocketpp::close::status::going_away, "server shutting down", ec);
  });
  {
    // Clients that answer the close go at once; a stalled one after the close handshake timeout.
    std::unique_lock<std::mutex> lock(m.mutex);
    m.closed.wait_for(lock, std::chrono::seconds(2), [&m] { return m.clients.empty(); });
  }
  m.ws.stop();
  if (m.thread.joinable()) m.thread.join();
}

uint16_t Server::port() const noexcept { return impl_->port; }

void Server::advertise(const std::vector<ChannelInfo>& channels) {
  Impl& m = *impl_;
  const std::string text = advertise_json(channels);
  // The channels join the list and go to the connected clients in one step on the I/O thread, where on_open runs
  // too: a client connecting meanwhile gets each channel once — in on_open's list or in this advertise, not both.
  asio::post(m.ws.get_io_service(), [&m, text, channels] {
    std::vector<Hdl> all;
    {
      std::lock_guard<std::mutex> lock(m.mutex);
      for (const ChannelInfo& c : channels) m.channels[c.id] = c;
      for (const auto& [h, c] : m.clients) all.push_back(h);
    }
    for (const Hdl& h : all) m.send_text(h, text);
  });
}

bool Server::has_subscribers(uint32_t channel_id) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const auto it = impl_->subscribers.find(channel_id);
  return it != impl_->subscribers.end() && it->second > 0;
}

void Server::send_message(uint32_t channel_id, uint64_t timestamp_ns, std::shared_ptr<const std::vector<uint8_t>> payload) {
  Impl& m = *impl_;
  const std::size_t size = payload->size();
  // The I/O thread itself behind (not a slow client: those are bounded in deliver): drop here.
  if (m.posted.load() + size > 4 * m.o.max_client_queue_bytes) {
    ++m.dropped;
    return;
  }
  m.posted += size;
  asio::post(m.ws.get_io_service(), [&m, channel_id, timestamp_ns, payload = std::move(payload), size] {
    m.posted -= size;
    m.deliver(channel_id, timestamp_ns, *payload);
  });
}

void Server::send_time(uint64_t timestamp_ns) {
  Impl& m = *impl_;
  asio::post(m.ws.get_io_service(), [&m, timestamp_ns] {
    const auto frame = time_frame(timestamp_ns);
    std::vector<Hdl> all;
    {
      std::lock_guard<std::mutex> lock(m.mutex);
      for (const auto& [h, c] : m.clients) all.push_back(h);
    }
    for (const Hdl& h : all) {
      websocketpp::lib::error_code ec;
      const auto con = m.ws.get_con_from_hdl(h, ec);
      if (ec || !con || con->get_buffered_amount() + frame.size() > m.o.max_client_queue_bytes) continue;
      con->send(frame.data(), frame.size(), websocketpp::frame::opcode::binary);
    }
  });
}

ServerStats Server::stats() const {
  ServerStats s;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    s.clients = impl_->clients.size();
  }
  s.sent = impl_->sent.load();
  s.dropped = impl_->dropped.load();
  s.bad_client_messages = impl_->bad.load();
  return s;
}

}  // namespace cornfusion::foxglove
