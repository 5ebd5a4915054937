// The Foxglove WebSocket protocol, subprotocol "foxglove.websocket.v1" (server side): the JSON messages a
// server sends (serverInfo, advertise, unadvertise, status), the client operations it parses (subscribe,
// unsubscribe) and the binary frames (message data, time). Plain library: strings and bytes, no sockets.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cornfusion::foxglove {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

/// One advertised channel: a topic with its encoding and schema.
struct ChannelInfo {
  uint32_t id = 0;
  std::string topic;
  std::string encoding = "cdr";
  std::string schema_name;           ///< e.g. "sensor_msgs/msg/Imu"
  std::string schema;                ///< the schema text (ros2msg: the concatenated .msg definitions)
  std::string schema_encoding = "ros2msg";
};

/// {"op":"serverInfo", ...}; capabilities e.g. {"time"} when the graph runs on sim time.
std::string server_info_json(const std::string& name, const std::vector<std::string>& capabilities,
                             const std::string& session_id);
/// {"op":"advertise","channels":[...]}.
std::string advertise_json(const std::vector<ChannelInfo>& channels);
/// {"op":"unadvertise","channelIds":[...]}.
std::string unadvertise_json(const std::vector<uint32_t>& channel_ids);
/// {"op":"status","level":0 info | 1 warning | 2 error,"message":...}.
std::string status_json(int level, const std::string& message);

/// What a client asked for.
struct ClientOp {
  enum class Kind { kSubscribe, kUnsubscribe, kOther } kind = Kind::kOther;
  std::string op;                                          ///< the "op" text (kOther: for the error message)
  std::vector<std::pair<uint32_t, uint32_t>> subscribe;    ///< (subscription id, channel id)
  std::vector<uint32_t> unsubscribe;                       ///< subscription ids
};
/// Parses a client's text message. @throws std::invalid_argument for text that is not a JSON object with
/// an "op", or a subscribe / unsubscribe whose fields are missing or not unsigned 32-bit integers.
ClientOp parse_client_op(const std::string& text);

/// Binary message data: opcode 0x01, uint32 subscription id, uint64 timestamp [ns], payload (little-endian).
std::vector<uint8_t> message_data_frame(uint32_t subscription_id, uint64_t timestamp_ns, const uint8_t* data,
                                        std::size_t size);
/// Binary time: opcode 0x02, uint64 timestamp [ns].
std::vector<uint8_t> time_frame(uint64_t timestamp_ns);

}  // namespace cornfusion::foxglove
