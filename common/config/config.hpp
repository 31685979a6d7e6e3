// Reading YAML into plain config structs with defaults.
//
// A Node is one YAML map with its origin (file) and key path. Fields are read with read(), which keeps
// the default when the key is absent and throws config::Error naming the file, the key path and the
// bad value when the type or range is wrong. finish() rejects keys nobody read, so a typo never
// silently falls back to a default.
#pragma once

#include <array>
#include <cmath>
#include <initializer_list>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace YAML { class Node; }

namespace mri::config {

// Exit status of a service given bad config (sysexits.h EX_CONFIG).
inline constexpr int kExitConfig = 78;

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Node {
 public:
  static Node load_file(const std::string& path);
  static Node load_string(const std::string& text, const std::string& origin);

  Node(const Node&) = default;
  Node& operator=(const Node&) = default;
  ~Node();

  bool has(const std::string& key) const;
  // A nested map; absent keys give an empty map, so its fields keep their defaults.
  Node child(const std::string& key);
  // The elements of a sequence of maps.
  std::vector<Node> children(const std::string& key);

  void read(const std::string& key, bool& value);
  void read(const std::string& key, int& value);
  void read(const std::string& key, unsigned& value);
  void read(const std::string& key, std::uint64_t& value);
  void read(const std::string& key, double& value);  // finite only
  void read(const std::string& key, std::string& value);
  void read(const std::string& key, std::vector<double>& value);
  void read(const std::string& key, std::vector<std::string>& value);
  void read(const std::string& key, std::array<double, 3>& value);
  void read(const std::string& key, std::array<double, 4>& value);

  // Reads and checks min <= value <= max.
  template <class T>
  void read(const std::string& key, T& value, T min, T max) {
    T candidate = value;
    read(key, candidate);
    if (!(candidate >= min && candidate <= max)) {
      std::ostringstream msg;
      msg << "must be in [" << min << ", " << max << "], got " << candidate;
      fail(key, msg.str());
    }
    value = candidate;
  }
  // Reads a string that must be one of the allowed words.
  void read_choice(const std::string& key, std::string& value, std::initializer_list<const char*> allowed);

  // Throws for keys of this map (and every child taken from it) that were never read.
  void finish() const;

  // Throws config::Error "<origin>: <path.key>: <message>".
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  std::string path_of(const std::string& key) const;
  const std::string& origin() const;

 private:
  struct State;
  explicit Node(std::shared_ptr<State> state);
  bool scalar(const std::string& key, YAML::Node& out) const;
  std::shared_ptr<State> state_;
};

// Throws config::Error naming the key when a cross-field condition does not hold.
inline void require(bool condition, const Node& node, const std::string& key, const std::string& message) {
  if (!condition) node.fail(key, message);
}

}  // namespace mri::config
