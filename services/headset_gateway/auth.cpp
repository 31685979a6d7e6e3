#include "auth.hpp"

#include <openssl/evp.h>

#include <cmath>
#include <cstdio>

namespace mri::gateway {

bool percent_decode(const std::string& in, std::string& out) {
  out.clear();
  out.reserve(in.size());
  auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (in[i] != '%') {
      out += in[i];
      continue;
    }
    if (i + 2 >= in.size()) return false;
    const int hi = hex(in[i + 1]), lo = hex(in[i + 2]);
    if (hi < 0 || lo < 0) return false;
    out += static_cast<char>(hi * 16 + lo);
    i += 2;
  }
  return true;
}

bool parse_query(const std::string& target, std::map<std::string, std::string>& out) {
  out.clear();
  const auto q = target.find('?');
  if (q == std::string::npos) return true;
  std::string query = target.substr(q + 1);
  if (const auto hash = query.find('#'); hash != std::string::npos) query.resize(hash);
  std::size_t start = 0;
  while (start <= query.size()) {
    std::size_t end = query.find('&', start);
    if (end == std::string::npos) end = query.size();
    const std::string pair = query.substr(start, end - start);
    if (!pair.empty()) {
      const auto eq = pair.find('=');
      std::string name, value;
      if (!percent_decode(pair.substr(0, eq), name)) return false;
      if (eq != std::string::npos && !percent_decode(pair.substr(eq + 1), value)) return false;
      out.emplace(std::move(name), std::move(value));
    }
    start = end + 1;
  }
  return true;
}

bool constant_time_equal(const std::string& a, const std::string& b) {
  const std::size_t n = std::max(a.size(), b.size());
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned char>(x ^ y);
  }
  return diff == 0;
}

std::string sha512_hex(const std::string& data) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_Digest(data.data(), data.size(), digest, &len, EVP_sha512(), nullptr);
  std::string out;
  out.reserve(2 * len);
  char byte[3];
  for (unsigned int i = 0; i < len; ++i) {
    std::snprintf(byte, sizeof byte, "%02x", digest[i]);
    out += byte;
  }
  return out;
}

bool rosauth_valid(const ClientOp& op, const std::string& token, double now_s, double max_skew_s, std::string& why) {
  if (token.empty()) {
    why = "no token is configured";
    return false;
  }
  const long long t = std::llround(std::floor(op.t_s)), end = std::llround(std::floor(op.end_s));
  const std::string expected =
      sha512_hex(token + op.client + op.dest + op.rand + std::to_string(t) + op.auth_level + std::to_string(end));
  if (!constant_time_equal(op.mac, expected)) {
    why = "the MAC does not match";
    return false;
  }
  if (std::abs(op.t_s - now_s) > max_skew_s) {
    why = "t is more than " + std::to_string(static_cast<int>(max_skew_s)) + " s from the gateway's clock";
    return false;
  }
  if (op.end_s < now_s) {
    why = "end has passed";
    return false;
  }
  return true;
}

bool query_authenticates(const std::string& target, const std::string& token) {
  if (token.empty()) return true;
  std::map<std::string, std::string> q;
  if (!parse_query(target, q)) return false;
  auto it = q.find("token");
  return it != q.end() && constant_time_equal(it->second, token);
}

}  // namespace mri::gateway
