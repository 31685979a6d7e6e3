// Conversions between nanosecond stamps and builtin_interfaces/Time.
#pragma once

#include "builtin_interfaces/msg/Time.h"
#include "clock/clock.hpp"

namespace mri::msg {

inline builtin_interfaces::msg::Time to_time(Nanoseconds ns) {
  builtin_interfaces::msg::Time t;
  Nanoseconds sec = ns / 1000000000;
  Nanoseconds rem = ns % 1000000000;
  if (rem < 0) {
    rem += 1000000000;
    sec -= 1;
  }
  t.sec(static_cast<int32_t>(sec));
  t.nanosec(static_cast<uint32_t>(rem));
  return t;
}

inline Nanoseconds to_ns(const builtin_interfaces::msg::Time& t) {
  return static_cast<Nanoseconds>(t.sec()) * 1000000000 + static_cast<Nanoseconds>(t.nanosec());
}

}  // namespace mri::msg
