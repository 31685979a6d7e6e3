#include "rosbridge.hpp"

#include <algorithm>
#include <cmath>

#include "rejections.hpp"

namespace mri::gateway {

namespace {
bool string_field(const Json& j, const char* key, std::string& out, bool required, ProtocolError& e) {
  auto it = j.find(key);
  if (it == j.end()) {
    if (required) {
      e.message = std::string("'") + key + "' is required";
      e.counter = rejected::missing_field;
    }
    return !required;
  }
  if (!it->is_string()) {
    e.message = std::string("'") + key + "' must be a string";
    e.counter = rejected::wrong_type;
    return false;
  }
  out = it->get<std::string>();
  return true;
}
}  // namespace

std::string ros2_type(const std::string& type, const char* kind) {
  const auto slash = type.find('/');
  if (slash == std::string::npos) return type;
  if (type.find('/', slash + 1) != std::string::npos) return type;  // pkg/msg/Type already
  return type.substr(0, slash) + "/" + kind + type.substr(slash);
}

namespace {
bool fail(ProtocolError& e, const std::string& message, const char* counter) {
  e.message = message;
  e.counter = counter;
  return false;
}

// A time as rosauth sends it: a number of seconds, or {secs, nsecs} / {sec, nanosec}.
bool seconds_field(const Json& j, const char* key, double& out, ProtocolError& e) {
  auto it = j.find(key);
  if (it == j.end()) return fail(e, std::string("'") + key + "' is required", rejected::missing_field);
  if (it->is_number()) {
    out = it->get<double>();
  } else if (it->is_object()) {
    const Json& o = *it;
    const char* s = o.contains("secs") ? "secs" : "sec";
    const char* n = o.contains("nsecs") ? "nsecs" : "nanosec";
    if (!o.contains(s) || !o[s].is_number()) return fail(e, std::string("'") + key + "' must hold seconds", rejected::wrong_type);
    out = o[s].get<double>() + (o.contains(n) && o[n].is_number() ? o[n].get<double>() * 1e-9 : 0.0);
  } else {
    return fail(e, std::string("'") + key + "' must be a time", rejected::wrong_type);
  }
  if (!std::isfinite(out)) return fail(e, std::string("'") + key + "' must be finite", rejected::wrong_type);
  return true;
}

bool integer_field(const Json& j, const char* key, long long& out, long long lo, long long hi, bool required, ProtocolError& e) {
  auto it = j.find(key);
  if (it == j.end() || it->is_null()) return required ? fail(e, std::string("'") + key + "' is required", rejected::missing_field) : true;
  if (!it->is_number_integer()) return fail(e, std::string("'") + key + "' must be an integer", rejected::wrong_type);
  out = it->get<long long>();
  if (out < lo || out > hi)
    return fail(e, std::string("'") + key + "' must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]", rejected::out_of_range);
  return true;
}
}  // namespace

std::optional<ClientOp> parse_op(const std::string& text, std::size_t max_bytes, ProtocolError& e) {
  if (text.size() > max_bytes) {
    e.message = "frame of " + std::to_string(text.size()) + " bytes exceeds the limit of " + std::to_string(max_bytes);
    e.counter = rejected::oversize;
    return std::nullopt;
  }
  Json j = Json::parse(text, nullptr, false);
  if (j.is_discarded()) {
    e.message = "malformed JSON";
    e.counter = rejected::malformed_json;
    return std::nullopt;
  }
  return parse_op(j, e);
}

std::optional<ClientOp> parse_cbor_op(const std::string& bytes, std::size_t max_bytes, ProtocolError& e) {
  if (bytes.size() > max_bytes) {
    e.message = "frame of " + std::to_string(bytes.size()) + " bytes exceeds the limit of " + std::to_string(max_bytes);
    e.counter = rejected::oversize;
    return std::nullopt;
  }
  Json j;
  try {
    j = Json::from_cbor(bytes.begin(), bytes.end(), true, false);
  } catch (const std::exception&) {
    j = Json(Json::value_t::discarded);
  }
  if (j.is_discarded()) {
    e.message = "a binary frame must hold JSON text or a CBOR message";
    e.counter = rejected::malformed_cbor;
    return std::nullopt;
  }
  return parse_op(j, e);
}

std::optional<ClientOp> parse_op(const Json& j, ProtocolError& e) {
  if (!j.is_object()) {
    e.message = "a message must be a JSON object";
    e.counter = rejected::not_object;
    return std::nullopt;
  }
  ClientOp op;
  if (auto it = j.find("id"); it != j.end()) {
    if (it->is_string()) {
      op.id = it->get<std::string>();
      op.id_json = *it;
    } else if (it->is_number_integer()) {
      op.id = std::to_string(it->get<long long>());
      op.id_json = *it;
    }
  }
  e.id = op.id_json;
  if (!string_field(j, "op", op.op, true, e)) return std::nullopt;
  if (op.op == "publish") {
    if (!string_field(j, "topic", op.topic, true, e)) return std::nullopt;
    auto it = j.find("msg");
    if (it == j.end() || !it->is_object()) {
      e.message = "'msg' must be an object";
      e.counter = rejected::wrong_type;
      return std::nullopt;
    }
    op.msg = *it;
  } else if (op.op == "subscribe") {
    if (!string_field(j, "topic", op.topic, true, e) || !string_field(j, "type", op.type, false, e)) return std::nullopt;
    if (!op.type.empty()) op.type = ros2_type(op.type);
    if (auto it = j.find("throttle_rate"); it != j.end() && !it->is_null()) {
      if (!it->is_number() || !std::isfinite(it->get<double>()) || it->get<double>() < 0) {
        e.message = "'throttle_rate' must be a non-negative number (ms)";
        e.counter = rejected::wrong_type;
        return std::nullopt;
      }
      op.throttle_rate_ms = it->get<double>();
    }
    if (auto it = j.find("delta"); it != j.end()) {
      if (!it->is_boolean()) {
        e.message = "'delta' must be true or false";
        e.counter = rejected::wrong_type;
        return std::nullopt;
      }
      op.delta = it->get<bool>();
    }
    if (auto it = j.find("frame"); it != j.end()) {
      if (!it->is_string() || (it->get<std::string>() != "sr" && it->get<std::string>() != "world")) {
        e.message = "'frame' must be \"sr\" or \"world\"";
        e.counter = rejected::wrong_type;
        return std::nullopt;
      }
      op.frame = it->get<std::string>();
    }
    if (auto it = j.find("compression"); it != j.end() && !it->is_null()) {
      const std::string comp = it->is_string() ? it->get<std::string>() : "";
      if (comp == "none" || comp.empty()) op.compression = Compression::none;
      else if (comp == "cbor") op.compression = Compression::cbor;
      else if (comp == "cbor-raw") op.compression = Compression::cbor_raw;
      else {
        e.message = "compression must be \"none\", \"cbor\" or \"cbor-raw\" (png is not offered)";
        e.counter = rejected::compression;
        return std::nullopt;
      }
    }
    long long queue = 0, frag = 0;
    if (!integer_field(j, "queue_length", queue, 0, 1000000, false, e)) return std::nullopt;
    op.queue_length = static_cast<int>(std::min<long long>(queue, 1000));
    if (!integer_field(j, "fragment_size", frag, 1, 1LL << 40, false, e)) return std::nullopt;
    op.fragment_size = static_cast<std::size_t>(frag);
  } else if (op.op == "advertise") {
    if (!string_field(j, "topic", op.topic, true, e) || !string_field(j, "type", op.type, true, e)) return std::nullopt;
    op.type = ros2_type(op.type);
    if (auto it = j.find("latch"); it != j.end() && !it->is_null()) {
      if (!it->is_boolean()) {
        e.message = "'latch' must be true or false";
        e.counter = rejected::wrong_type;
        return std::nullopt;
      }
      op.latch = it->get<bool>();
    }
  } else if (op.op == "unadvertise" || op.op == "unsubscribe") {
    if (!string_field(j, "topic", op.topic, true, e)) return std::nullopt;
  } else if (op.op == "call_service") {
    if (!string_field(j, "service", op.service, true, e)) return std::nullopt;
    if (auto it = j.find("args"); it != j.end()) op.args = *it;
    if (!string_field(j, "type", op.type, false, e)) return std::nullopt;
  } else if (op.op == "auth") {
    if (j.contains("mac")) {  // rosauth, as roslib's ros.authenticate() sends it
      if (!string_field(j, "mac", op.mac, true, e) || !string_field(j, "client", op.client, true, e) ||
          !string_field(j, "dest", op.dest, true, e) || !string_field(j, "rand", op.rand, true, e) ||
          !string_field(j, "level", op.auth_level, true, e) || !seconds_field(j, "t", op.t_s, e) || !seconds_field(j, "end", op.end_s, e))
        return std::nullopt;
    } else if (!string_field(j, "token", op.token, true, e)) {
      return std::nullopt;
    }
  } else if (op.op == "set_level") {
    if (!string_field(j, "level", op.level, true, e)) return std::nullopt;
    if (status_level(op.level) < 0) {
      e.message = "level must be none, error, warning or info";
      e.counter = rejected::wrong_type;
      return std::nullopt;
    }
  } else if (op.op == "fragment") {
    if (!string_field(j, "id", op.id, true, e) || !string_field(j, "data", op.data, true, e) ||
        !integer_field(j, "num", op.num, 0, 1LL << 30, true, e) || !integer_field(j, "total", op.total, 1, 1LL << 30, true, e))
      return std::nullopt;
    if (op.num >= op.total) {
      e.message = "fragment 'num' must be below 'total'";
      e.counter = rejected::out_of_range;
      return std::nullopt;
    }
  } else {
    e.message = "unknown op '" + op.op + "'";
    e.counter = rejected::unknown_op;
    return std::nullopt;
  }
  return op;
}

std::string status_message(const std::string& level, const std::string& message, const Json& id) {
  Json j{{"op", "status"}, {"level", level}, {"msg", message}};
  if (!id.is_null() && !(id.is_string() && id.get<std::string>().empty())) j["id"] = id;
  return j.dump();
}

std::string service_response(const std::string& service, const Json& values, bool result, const Json& id) {
  Json j{{"op", "service_response"}, {"service", service}, {"values", values}, {"result", result}};
  if (!id.is_null() && !(id.is_string() && id.get<std::string>().empty())) j["id"] = id;
  return j.dump();
}

int status_level(const std::string& name) {
  if (name == "none") return 0;
  if (name == "error") return 1;
  if (name == "warning") return 2;
  if (name == "info") return 3;
  return -1;
}

std::vector<std::string> fragment(const std::string& text, std::size_t size, const std::string& id) {
  if (size == 0 || text.size() <= size) return {text};
  const std::size_t total = (text.size() + size - 1) / size;
  std::vector<std::string> out;
  out.reserve(total);
  for (std::size_t i = 0; i < total; ++i)
    out.push_back(Json{{"op", "fragment"}, {"id", id}, {"data", text.substr(i * size, size)}, {"num", i}, {"total", total}}.dump());
  return out;
}

Defragmenter::Result Defragmenter::add(const ClientOp& f, double now, std::string& out, ProtocolError& e) {
  // Expire what did not complete in time.
  for (auto it = partial_.begin(); it != partial_.end();) {
    if (now - it->second.started_s > timeout_s_) {
      for (const auto& p : it->second.parts) bytes_ -= p.size();
      it = partial_.erase(it);
    } else {
      ++it;
    }
  }
  auto it = std::find_if(partial_.begin(), partial_.end(), [&](const auto& p) { return p.first == f.id; });
  if (it == partial_.end()) {
    if (partial_.size() >= max_messages_) {
      fail(e, "too many fragmented messages in progress (at most " + std::to_string(max_messages_) + ")", rejected::fragments);
      return Result::refused;
    }
    if (static_cast<unsigned long long>(f.total) > max_bytes_) {
      fail(e, "a message of " + std::to_string(f.total) + " fragments exceeds the frame limit", rejected::fragments);
      return Result::refused;
    }
    Partial p;
    p.parts.resize(static_cast<std::size_t>(f.total));
    p.have.assign(static_cast<std::size_t>(f.total), 0);
    p.started_s = now;
    partial_.emplace_back(f.id, std::move(p));
    it = partial_.end() - 1;
  }
  Partial& p = it->second;
  if (static_cast<long long>(p.parts.size()) != f.total) {
    fail(e, "fragment " + f.id + ": 'total' changed from " + std::to_string(p.parts.size()) + " to " + std::to_string(f.total),
         rejected::fragments);
    for (const auto& part : p.parts) bytes_ -= part.size();
    partial_.erase(it);
    return Result::refused;
  }
  const auto n = static_cast<std::size_t>(f.num);
  if (p.have[n]) return Result::incomplete;  // a repeat
  if (bytes_ + f.data.size() > max_bytes_) {
    fail(e, "fragmented message exceeds the frame limit of " + std::to_string(max_bytes_) + " bytes", rejected::oversize);
    for (const auto& part : p.parts) bytes_ -= part.size();
    partial_.erase(it);
    return Result::refused;
  }
  p.parts[n] = f.data;
  p.have[n] = 1;
  bytes_ += f.data.size();
  if (++p.received < f.total) return Result::incomplete;
  out.clear();
  for (const auto& part : p.parts) {
    out += part;
    bytes_ -= part.size();
  }
  partial_.erase(it);
  return Result::complete;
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
