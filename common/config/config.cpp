#include "config/config.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <limits>
#include <set>

namespace mri::config {

struct Node::State {
  YAML::Node yaml;
  std::string origin;
  std::string path;  // dotted key path of this map, empty at the root
  std::set<std::string> used;
  std::vector<std::shared_ptr<State>> children;
};

Node::Node(std::shared_ptr<State> state) : state_(std::move(state)) {}
Node::~Node() = default;

namespace {
// Const lookup: yaml-cpp's non-const operator[] may insert the key.
YAML::Node lookup(const YAML::Node& map, const std::string& key) { return map[key]; }

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "null";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a sequence";
  return "a map";
}

}  // namespace

Node Node::load_string(const std::string& text, const std::string& origin) {
  YAML::Node yaml;
  try {
    yaml = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw Error(origin + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  if (yaml.IsNull()) yaml = YAML::Node(YAML::NodeType::Map);
  if (!yaml.IsMap()) throw Error(origin + ": the top level must be a map of keys, got " + describe(yaml));
  auto state = std::make_shared<State>();
  state->yaml = yaml;
  state->origin = origin;
  return Node(state);
}

Node Node::load_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open config file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return load_string(buffer.str(), path);
}

const std::string& Node::origin() const { return state_->origin; }

std::string Node::path_of(const std::string& key) const {
  return state_->path.empty() ? key : state_->path + "." + key;
}

void Node::fail(const std::string& key, const std::string& message) const {
  throw Error(state_->origin + ": " + path_of(key) + ": " + message);
}

bool Node::has(const std::string& key) const { return lookup(state_->yaml, key).IsDefined(); }

Node Node::child(const std::string& key) {
  state_->used.insert(key);
  auto state = std::make_shared<State>();
  state->origin = state_->origin;
  state->path = path_of(key);
  const YAML::Node sub = lookup(state_->yaml, key);
  if (!sub.IsDefined() || sub.IsNull()) {
    state->yaml = YAML::Node(YAML::NodeType::Map);
  } else if (!sub.IsMap()) {
    fail(key, "must be a map, got " + describe(sub));
  } else {
    state->yaml = sub;
  }
  state_->children.push_back(state);
  return Node(state);
}

std::vector<Node> Node::children(const std::string& key) {
  state_->used.insert(key);
  std::vector<Node> out;
  const YAML::Node seq = lookup(state_->yaml, key);
  if (!seq.IsDefined() || seq.IsNull()) return out;
  if (!seq.IsSequence()) fail(key, "must be a sequence, got " + describe(seq));
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const std::string item = key + "[" + std::to_string(i) + "]";
    if (!seq[i].IsMap()) fail(item, "must be a map, got " + describe(seq[i]));
    auto state = std::make_shared<State>();
    state->origin = state_->origin;
    state->path = path_of(item);
    state->yaml = seq[i];
    state_->children.push_back(state);
    out.push_back(Node(state));
  }
  return out;
}

bool Node::scalar(const std::string& key, YAML::Node& out) const {
  state_->used.insert(key);
  const YAML::Node value = lookup(state_->yaml, key);
  if (!value.IsDefined()) return false;
  if (!value.IsScalar()) fail(key, "must be a single value, got " + describe(value));
  out.reset(value);  // rebinds; operator= would write into the node
  return true;
}

namespace {
template <class T>
bool convert(const YAML::Node& node, T& out) {
  try {
    out = node.as<T>();
    return true;
  } catch (const YAML::Exception&) {
    return false;
  }
}
}  // namespace

void Node::read(const std::string& key, bool& value) {
  YAML::Node n;
  if (scalar(key, n)) {
    if (!convert(n, value)) fail(key, "must be true or false, got " + describe(n));
  }
}

void Node::read(const std::string& key, int& value) {
  YAML::Node n;
  if (scalar(key, n)) {
    long long v = 0;
    if (!convert(n, v) || v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      fail(key, "must be an integer, got " + describe(n));
    value = static_cast<int>(v);
  }
}

void Node::read(const std::string& key, unsigned& value) {
  YAML::Node n;
  if (scalar(key, n)) {
    long long v = 0;
    if (!convert(n, v) || v < 0 || v > static_cast<long long>(std::numeric_limits<unsigned>::max()))
      fail(key, "must be a non-negative integer, got " + describe(n));
    value = static_cast<unsigned>(v);
  }
}

void Node::read(const std::string& key, std::uint64_t& value) {
  YAML::Node n;
  if (scalar(key, n)) {
    long long v = 0;
    if (!convert(n, v) || v < 0) fail(key, "must be a non-negative integer, got " + describe(n));
    value = static_cast<std::uint64_t>(v);
  }
}

void Node::read(const std::string& key, double& value) {
  YAML::Node n;
  if (scalar(key, n)) {
    double v = 0;
    if (!convert(n, v)) fail(key, "must be a number, got " + describe(n));
    if (!std::isfinite(v)) fail(key, "must be a finite number, got " + describe(n));
    value = v;
  }
}

void Node::read(const std::string& key, std::string& value) {
  YAML::Node n;
  if (scalar(key, n)) value = n.Scalar();
}

void Node::read_choice(const std::string& key, std::string& value, std::initializer_list<const char*> allowed) {
  std::string v = value;
  read(key, v);
  std::string list;
  for (const char* a : allowed) {
    if (v == a) {
      value = v;
      return;
    }
    list += list.empty() ? a : std::string(", ") + a;
  }
  fail(key, "must be one of " + list + ", got '" + v + "'");
}

namespace {
template <class T>
void read_sequence(Node& self, const YAML::Node& seq, const std::string& key, std::vector<T>& out,
                   const char* what) {
  if (!seq.IsSequence()) self.fail(key, std::string("must be a sequence of ") + what + ", got " + describe(seq));
  std::vector<T> values;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    T v{};
    if (!seq[i].IsScalar() || !convert(seq[i], v))
      self.fail(key + "[" + std::to_string(i) + "]", std::string("must be ") + what + ", got " + describe(seq[i]));
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(v)) self.fail(key + "[" + std::to_string(i) + "]", "must be finite, got " + describe(seq[i]));
    }
    values.push_back(v);
  }
  out = std::move(values);
}
}  // namespace

void Node::read(const std::string& key, std::vector<double>& value) {
  state_->used.insert(key);
  const YAML::Node seq = lookup(state_->yaml, key);
  if (!seq.IsDefined()) return;
  read_sequence(*this, seq, key, value, "a number");
}

void Node::read(const std::string& key, std::vector<std::string>& value) {
  state_->used.insert(key);
  const YAML::Node seq = lookup(state_->yaml, key);
  if (!seq.IsDefined()) return;
  read_sequence(*this, seq, key, value, "a string");
}

namespace {
template <std::size_t N>
void read_fixed(Node& self, const std::string& key, std::array<double, N>& value) {
  std::vector<double> v(value.begin(), value.end());
  self.read(key, v);
  if (v.size() != N) {
    self.fail(key, "must have " + std::to_string(N) + " numbers, got " + std::to_string(v.size()));
  }
  std::copy(v.begin(), v.end(), value.begin());
}
}  // namespace

void Node::read(const std::string& key, std::array<double, 3>& value) { read_fixed(*this, key, value); }
void Node::read(const std::string& key, std::array<double, 4>& value) { read_fixed(*this, key, value); }

void Node::finish() const {
  for (const auto& entry : state_->yaml) {
    const std::string key = entry.first.as<std::string>();
    if (!state_->used.count(key)) fail(key, "unknown key");
  }
  for (const auto& child : state_->children) Node(child).finish();
}

}  // namespace mri::config
