#include "foxglove_protocol.hpp"

namespace mri::foxglove {

namespace {
void le(std::string& out, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
bool uint32_field(const Json& j, const char* key, std::uint32_t& out) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_number_unsigned() || it->get<std::uint64_t>() > 0xffffffffull) return false;
  out = static_cast<std::uint32_t>(it->get<std::uint64_t>());
  return true;
}
bool string_field(const Json& j, const char* key, std::string& out) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_string()) return false;
  out = it->get<std::string>();
  return true;
}
}  // namespace

std::string server_info(const std::string& name, const std::vector<std::string>& capabilities, const std::string& session_id) {
  return Json{{"op", "serverInfo"},
              {"name", name},
              {"capabilities", capabilities},
              {"supportedEncodings", {"cdr"}},
              {"metadata", Json::object()},
              {"sessionId", session_id}}
      .dump();
}

std::string advertise(const std::vector<Channel>& channels) {
  Json list = Json::array();
  for (const Channel& c : channels)
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  return Json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string status(Level level, const std::string& message) {
  return Json{{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}}.dump();
}

std::string message_data(std::uint32_t subscription_id, std::uint64_t receive_time_ns, const std::uint8_t* data, std::size_t size) {
  std::string out;
  out.reserve(13 + size);
  out.push_back(1);
  le(out, subscription_id, 4);
  le(out, receive_time_ns, 8);
  out.append(reinterpret_cast<const char*>(data), size);
  return out;
}

std::string time_frame(std::uint64_t time_ns) {
  std::string out(1, static_cast<char>(2));
  le(out, time_ns, 8);
  return out;
}

std::optional<ClientOp> parse_client_op(const std::string& text, std::string& error) {
  const Json j = Json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    error = "not a JSON object";
    return std::nullopt;
  }
  ClientOp op;
  if (!string_field(j, "op", op.op)) {
    error = "no 'op' string";
    return std::nullopt;
  }
  auto list = [&](const char* key) -> const Json* {
    auto it = j.find(key);
    if (it == j.end() || !it->is_array()) {
      error = op.op + ": '" + key + "' must be a list";
      return nullptr;
    }
    return &*it;
  };
  if (op.op == "subscribe") {
    op.kind = ClientOp::Kind::subscribe;
    const Json* subs = list("subscriptions");
    if (!subs) return std::nullopt;
    for (const Json& s : *subs) {
      Subscribe x;
      if (!s.is_object() || !uint32_field(s, "id", x.id) || !uint32_field(s, "channelId", x.channel_id)) {
        error = "subscribe: each subscription needs an unsigned 'id' and 'channelId'";
        return std::nullopt;
      }
      op.subscriptions.push_back(x);
    }
    return op;
  }
  if (op.op == "unsubscribe" || op.op == "unadvertise") {
    op.kind = op.op == "unsubscribe" ? ClientOp::Kind::unsubscribe : ClientOp::Kind::unadvertise;
    const char* key = op.op == "unsubscribe" ? "subscriptionIds" : "channelIds";
    const Json* ids = list(key);
    if (!ids) return std::nullopt;
    for (const Json& id : *ids) {
      if (!id.is_number_unsigned() || id.get<std::uint64_t>() > 0xffffffffull) {
        error = op.op + ": '" + key + "' holds unsigned ids";
        return std::nullopt;
      }
      op.ids.push_back(static_cast<std::uint32_t>(id.get<std::uint64_t>()));
    }
    return op;
  }
  if (op.op == "advertise") {
    op.kind = ClientOp::Kind::advertise;
    const Json* chans = list("channels");
    if (!chans) return std::nullopt;
    for (const Json& c : *chans) {
      ClientChannel x;
      if (!c.is_object() || !uint32_field(c, "id", x.id) || !string_field(c, "topic", x.topic) || !string_field(c, "encoding", x.encoding)) {
        error = "advertise: each channel needs an unsigned 'id', a 'topic' and an 'encoding'";
        return std::nullopt;
      }
      string_field(c, "schemaName", x.schema_name);
      op.channels.push_back(std::move(x));
    }
    return op;
  }
  op.kind = ClientOp::Kind::other;
  return op;
}

std::optional<ClientMessage> parse_client_binary(const std::string& bytes, std::string& error) {
  if (bytes.empty()) {
    error = "an empty binary frame";
    return std::nullopt;
  }
  if (static_cast<std::uint8_t>(bytes[0]) != 1) {
    error = "binary opcode " + std::to_string(static_cast<std::uint8_t>(bytes[0])) + " is not supported (only 1, message data)";
    return std::nullopt;
  }
  if (bytes.size() < 5) {
    error = "message data shorter than its channel id";
    return std::nullopt;
  }
  ClientMessage m;
  for (int i = 0; i < 4; ++i) m.channel_id |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(bytes[1 + i])) << (8 * i);
  m.payload.assign(bytes.begin() + 5, bytes.end());
  return m;
}

}  // namespace mri::foxglove
