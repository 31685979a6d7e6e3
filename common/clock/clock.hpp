// Time sources. Services ask a Clock for time; algorithms take time or dt as arguments.
#pragma once

#include <chrono>
#include <cstdint>

namespace mri {

using Nanoseconds = std::int64_t;

class Clock {
 public:
  virtual ~Clock() = default;
  // Nanoseconds since the epoch of the clock the services share (stamps).
  virtual Nanoseconds now_ns() const = 0;
};

// Wall clock (CLOCK_REALTIME): the shared epoch for stamps across processes and hosts.
class SystemClock final : public Clock {
 public:
  Nanoseconds now_ns() const override {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
  }
};

// Monotonic clock (CLOCK_MONOTONIC): for loop timing and timeouts inside one process.
class SteadyClock final : public Clock {
 public:
  Nanoseconds now_ns() const override {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
};

inline double to_seconds(Nanoseconds ns) { return static_cast<double>(ns) * 1e-9; }
inline Nanoseconds from_seconds(double s) { return static_cast<Nanoseconds>(s * 1e9); }

}  // namespace mri
