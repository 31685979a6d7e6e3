// Levelled logging to stderr, one line per message. Thread safe.
#pragma once

#include <mutex>
#include <sstream>
#include <string>
#include <string_view>

namespace mri::log {

enum class Level { debug = 0, info = 1, warn = 2, error = 3, off = 4 };

// Parses "debug", "info", "warn", "error", "off"; throws std::invalid_argument otherwise.
Level parse_level(std::string_view text);
const char* to_string(Level level);

void set_level(Level level);
Level level();
// Name printed in every line, normally the service name.
void set_component(std::string name);

bool enabled(Level level);
void write(Level level, const std::string& message);

template <class... Args>
void emit(Level lvl, const Args&... args) {
  if (!enabled(lvl)) return;
  std::ostringstream out;
  (out << ... << args);
  write(lvl, out.str());
}

// Lets a repeated message through at most once per period, so bad input at the sample rate does not
// flood the log (the counters on `diagnostics` count every occurrence). Thread safe.
class Throttle {
 public:
  explicit Throttle(double period_s = 1.0) : period_ns_(static_cast<long long>(period_s * 1e9)) {}
  // True when the message may go out now; `held_back` gets how many were held back since the last.
  bool allow(unsigned long long* held_back = nullptr);

 private:
  long long period_ns_;
  long long last_ns_ = 0;
  unsigned long long held_ = 0;
  bool any_ = false;
  std::mutex mutex_;
};

template <class... Args> void debug(const Args&... args) { emit(Level::debug, args...); }
template <class... Args> void info(const Args&... args) { emit(Level::info, args...); }
template <class... Args> void warn(const Args&... args) { emit(Level::warn, args...); }
template <class... Args> void error(const Args&... args) { emit(Level::error, args...); }

}  // namespace mri::log
