#include "rosbridge.hpp"

#include <cmath>

namespace mri::gateway {

namespace {
bool string_field(const Json& j, const char* key, std::string& out, bool required, ProtocolError& e) {
  auto it = j.find(key);
  if (it == j.end()) {
    if (required) {
      e.message = std::string("'") + key + "' is required";
      e.counter = "rejected.missing_field";
    }
    return !required;
  }
  if (!it->is_string()) {
    e.message = std::string("'") + key + "' must be a string";
    e.counter = "rejected.wrong_type";
    return false;
  }
  out = it->get<std::string>();
  return true;
}
}  // namespace

std::optional<ClientOp> parse_op(const std::string& text, std::size_t max_bytes, ProtocolError& e) {
  if (text.size() > max_bytes) {
    e.message = "frame of " + std::to_string(text.size()) + " bytes exceeds the limit of " + std::to_string(max_bytes);
    e.counter = "rejected.oversize";
    return std::nullopt;
  }
  Json j = Json::parse(text, nullptr, false);
  if (j.is_discarded()) {
    e.message = "malformed JSON";
    e.counter = "rejected.malformed_json";
    return std::nullopt;
  }
  if (!j.is_object()) {
    e.message = "a message must be a JSON object";
    e.counter = "rejected.not_object";
    return std::nullopt;
  }
  ClientOp op;
  if (auto it = j.find("id"); it != j.end()) {
    if (it->is_string()) op.id = it->get<std::string>();
    else if (it->is_number_integer()) op.id = std::to_string(it->get<long long>());
  }
  e.id = op.id;
  if (!string_field(j, "op", op.op, true, e)) return std::nullopt;
  if (op.op == "publish") {
    if (!string_field(j, "topic", op.topic, true, e)) return std::nullopt;
    auto it = j.find("msg");
    if (it == j.end() || !it->is_object()) {
      e.message = "'msg' must be an object";
      e.counter = "rejected.wrong_type";
      return std::nullopt;
    }
    op.msg = *it;
  } else if (op.op == "subscribe") {
    if (!string_field(j, "topic", op.topic, true, e) || !string_field(j, "type", op.type, false, e)) return std::nullopt;
    if (auto it = j.find("throttle_rate"); it != j.end()) {
      if (!it->is_number() || !std::isfinite(it->get<double>()) || it->get<double>() < 0) {
        e.message = "'throttle_rate' must be a non-negative number (ms)";
        e.counter = "rejected.wrong_type";
        return std::nullopt;
      }
      op.throttle_rate_ms = it->get<double>();
    }
    if (auto it = j.find("delta"); it != j.end()) {
      if (!it->is_boolean()) {
        e.message = "'delta' must be true or false";
        e.counter = "rejected.wrong_type";
        return std::nullopt;
      }
      op.delta = it->get<bool>();
    }
    if (auto it = j.find("frame"); it != j.end()) {
      if (!it->is_string() || (it->get<std::string>() != "sr" && it->get<std::string>() != "world")) {
        e.message = "'frame' must be \"sr\" or \"world\"";
        e.counter = "rejected.wrong_type";
        return std::nullopt;
      }
      op.frame = it->get<std::string>();
    }
    if (auto it = j.find("compression"); it != j.end()) {
      const std::string comp = it->is_string() ? it->get<std::string>() : "";
      if (comp != "none" && comp != "cbor") {
        e.message = "compression must be \"none\" or \"cbor\"";
        e.counter = "rejected.compression";
        return std::nullopt;
      }
      op.cbor = comp == "cbor";
    }
    if (auto it = j.find("queue_length"); it != j.end()) {
      if (!it->is_number_integer() || it->get<long long>() < 0) {
        e.message = "'queue_length' must be a non-negative integer";
        e.counter = "rejected.wrong_type";
        return std::nullopt;
      }
      op.queue_length = static_cast<int>(std::min<long long>(it->get<long long>(), 1000));
    }
  } else if (op.op == "advertise") {
    if (!string_field(j, "topic", op.topic, true, e) || !string_field(j, "type", op.type, true, e)) return std::nullopt;
  } else if (op.op == "unadvertise" || op.op == "unsubscribe") {
    if (!string_field(j, "topic", op.topic, true, e)) return std::nullopt;
  } else if (op.op == "call_service") {
    if (!string_field(j, "service", op.service, true, e)) return std::nullopt;
    if (auto it = j.find("args"); it != j.end()) op.args = *it;
  } else if (op.op == "auth") {
    if (!string_field(j, "token", op.token, true, e)) return std::nullopt;
  } else {
    e.message = "unknown op '" + op.op + "'";
    e.counter = "rejected.unknown_op";
    return std::nullopt;
  }
  return op;
}

std::string status_message(const std::string& level, const std::string& message, const std::string& id) {
  Json j{{"op", "status"}, {"level", level}, {"msg", message}};
  if (!id.empty()) j["id"] = id;
  return j.dump();
}

std::string service_response(const std::string& service, const Json& values, bool result, const std::string& id) {
  Json j{{"op", "service_response"}, {"service", service}, {"values", values}, {"result", result}};
  if (!id.empty()) j["id"] = id;
  return j.dump();
}

namespace {
const char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
}

std::string base64_encode(const std::uint8_t* d, std::size_t n) {
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t v = (std::uint32_t(d[i]) << 16) | (i + 1 < n ? std::uint32_t(d[i + 1]) << 8 : 0) |
                            (i + 2 < n ? std::uint32_t(d[i + 2]) : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < n ? kAlphabet[(v >> 6) & 63] : '=';
    out += i + 2 < n ? kAlphabet[v & 63] : '=';
  }
  return out;
}

bool base64_decode(const std::string& s, std::vector<std::uint8_t>& out) {
  out.clear();
  if (s.size() % 4 != 0) return false;
  out.reserve(s.size() / 4 * 3);
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  for (std::size_t i = 0; i < s.size(); i += 4) {
    int v[4];
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = s[i + static_cast<std::size_t>(k)];
      if (c == '=' && i + 4 == s.size() && k >= 2) {
        v[k] = 0;
        ++pad;
      } else if ((v[k] = value(c)) < 0 || pad) {
        return false;
      }
    }
    const std::uint32_t w = (std::uint32_t(v[0]) << 18) | (std::uint32_t(v[1]) << 12) | (std::uint32_t(v[2]) << 6) | std::uint32_t(v[3]);
    out.push_back(static_cast<std::uint8_t>(w >> 16));
    if (pad < 2) out.push_back(static_cast<std::uint8_t>((w >> 8) & 0xff));
    if (pad < 1) out.push_back(static_cast<std::uint8_t>(w & 0xff));
  }
  return true;
}

bool get_number(const Json& obj, const char* key, double& out, std::string& error) {
  if (!obj.is_object()) {
    error = "expected an object holding '" + std::string(key) + "'";
    return false;
  }
  auto it = obj.find(key);
  if (it == obj.end() || !it->is_number()) {
    error = "'" + std::string(key) + "' must be a number";
    return false;
  }
  out = it->get<double>();
  if (!std::isfinite(out)) {
    error = "'" + std::string(key) + "' must be finite";
    return false;
  }
  return true;
}

bool RateLimiter::allow(double now) {
  if (last_ >= 0) tokens_ = std::min(burst_, tokens_ + (now - last_) * rate_);
  last_ = now;
  if (tokens_ < 1.0) return false;
  tokens_ -= 1.0;
  return true;
}

}  // namespace mri::gateway
