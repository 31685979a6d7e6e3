// How a headset client proves it may use the gateway: the token in the WebSocket URL's query
// (?token=..., percent-encoded or not), an auth op with the token, or rosauth's fields (roslib's
// ros.authenticate()) with a MAC made from the token. No sockets here.
#pragma once

#include <map>
#include <string>

#include "rosbridge.hpp"

namespace mri::gateway {

// Decodes %XX escapes; a '+' stays a '+' (tokens may hold one). False on a bad escape.
bool percent_decode(const std::string& in, std::string& out);
// The parameters of a request target's query ("/path?a=1&b=%2B" gives a: "1", b: "+"), each name and
// value percent-decoded; the first of a repeated name counts. False when an escape is malformed.
bool parse_query(const std::string& target, std::map<std::string, std::string>& out);
// Equal strings, compared in time that depends on their lengths only.
bool constant_time_equal(const std::string& a, const std::string& b);
// SHA-512 of data, lower-case hex.
std::string sha512_hex(const std::string& data);

// The rosauth check with the token as the secret: mac is the SHA-512 hex of
// token + client + dest + rand + t + level + end (t and end in whole seconds, as rosauth writes
// them); t within max_skew_s of now and end not past. why says what failed.
bool rosauth_valid(const ClientOp& op, const std::string& token, double now_s, double max_skew_s, std::string& why);

// What the token allows a connection: true when token is empty (no auth configured) or the
// target's query carries token=<token> exactly.
bool query_authenticates(const std::string& target, const std::string& token);

}  // namespace mri::gateway
