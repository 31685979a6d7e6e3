#include "log/log.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <mutex>
#include <stdexcept>

namespace mri::log {
namespace {
std::atomic<Level> g_level{Level::info};
std::mutex g_mutex;
std::string g_component = "mri";
}  // namespace

Level parse_level(std::string_view text) {
  if (text == "debug") return Level::debug;
  if (text == "info") return Level::info;
  if (text == "warn") return Level::warn;
  if (text == "error") return Level::error;
  if (text == "off") return Level::off;
  throw std::invalid_argument("unknown log level '" + std::string(text) +
                              "' (expected debug, info, warn, error or off)");
}

const char* to_string(Level level) {
  switch (level) {
    case Level::debug: return "debug";
    case Level::info: return "info";
    case Level::warn: return "warn";
    case Level::error: return "error";
    case Level::off: return "off";
  }
  return "?";
}

void set_level(Level level) { g_level.store(level); }
Level level() { return g_level.load(); }

void set_component(std::string name) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_component = std::move(name);
}

bool enabled(Level lvl) { return lvl >= g_level.load() && lvl != Level::off; }

void write(Level lvl, const std::string& message) {
  const auto now = std::chrono::system_clock::now();
  const auto secs = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char stamp[32];
  std::snprintf(stamp, sizeof stamp, "%02d:%02d:%02d.%03d", tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "%s %-5s %s: %s\n", stamp, to_string(lvl), g_component.c_str(), message.c_str());
  std::fflush(stderr);
}

bool Throttle::allow(unsigned long long* held_back) {
  const long long now = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
  std::lock_guard<std::mutex> lock(mutex_);
  if (any_ && now - last_ns_ < period_ns_) {
    ++held_;
    return false;
  }
  if (held_back) *held_back = held_;
  held_ = 0;
  last_ns_ = now;
  any_ = true;
  return true;
}

}  // namespace mri::log
