#include "cornfusion/foxglove/protocol.hpp"

#include <cstring>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace cornfusion::foxglove {
namespace {

using json = nlohmann::json;

uint32_t u32(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number_unsigned() || it->get<uint64_t>() > std::numeric_limits<uint32_t>::max()) {
    throw std::invalid_argument(std::string("'") + key + "' must be an unsigned 32-bit integer");
  }
  return it->get<uint32_t>();
}

void put_le(std::vector<uint8_t>& out, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

}  // namespace

std::string server_info_json(const std::string& name, const std::vector<std::string>& capabilities,
                             const std::string& session_id) {
  return json{{"op", "serverInfo"},
              {"name", name},
              {"capabilities", capabilities},
              {"supportedEncodings", json::array()},
              {"metadata", json::object()},
              {"sessionId", session_id}}
      .dump();
}

std::string advertise_json(const std::vector<ChannelInfo>& channels) {
  json list = json::array();
  for (const ChannelInfo& c : channels) {
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  }
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string unadvertise_json(const std::vector<uint32_t>& channel_ids) {
  return json{{"op", "unadvertise"}, {"channelIds", channel_ids}}.dump();
}

std::string status_json(int level, const std::string& message) {
  return json{{"op", "status"}, {"level", level}, {"message", message}}.dump();
}

ClientOp parse_client_op(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("not JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) throw std::invalid_argument("not an object with an \"op\"");
  ClientOp op;
  op.op = j["op"].get<std::string>();
  if (op.op == "subscribe") {
    op.kind = ClientOp::Kind::kSubscribe;
    if (!j.contains("subscriptions") || !j["subscriptions"].is_array()) throw std::invalid_argument("subscribe without \"subscriptions\"");
    for (const json& s : j["subscriptions"]) {
      if (!s.is_object()) throw std::invalid_argument("a subscription is not an object");
      op.subscribe.emplace_back(u32(s, "id"), u32(s, "channelId"));
    }
  } else if (op.op == "unsubscribe") {
    op.kind = ClientOp::Kind::kUnsubscribe;
    if (!j.contains("subscriptionIds") || !j["subscriptionIds"].is_array()) throw std::invalid_argument("unsubscribe without \"subscriptionIds\"");
    for (const json& s : j["subscriptionIds"]) {
      if (!s.is_number_unsigned() || s.get<uint64_t>() > std::numeric_limits<uint32_t>::max()) {
        throw std::invalid_argument("a subscription id is not an unsigned 32-bit integer");
      }
      op.unsubscribe.push_back(s.get<uint32_t>());
    }
  }
  return op;
}

std::vector<uint8_t> message_data_frame(uint32_t subscription_id, uint64_t timestamp_ns, const uint8_t* data,
                                        std::size_t size) {
  std::vector<uint8_t> out;
  out.reserve(13 + size);
  out.push_back(0x01);
  put_le(out, subscription_id, 4);
  put_le(out, timestamp_ns, 8);
  out.insert(out.end(), data, data + size);
  return out;
}

std::vector<uint8_t> time_frame(uint64_t timestamp_ns) {
  std::vector<uint8_t> out;
  out.push_back(0x02);
  put_le(out, timestamp_ns, 8);
  return out;
}

}  // namespace cornfusion::foxglove
