// Conversions between nanosecond stamps and builtin_interfaces/Time, and a message header from both.
#pragma once

#include <string>

#include "builtin_interfaces/msg/Time.h"
#include "clock/clock.hpp"
#include "std_msgs/msg/Header.h"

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

// A header stamped at stamp_ns (on the clock the message's time is read on) in frame_id.
inline std_msgs::msg::Header header(Nanoseconds stamp_ns, const std::string& frame_id) {
  std_msgs::msg::Header h;
  h.stamp(to_time(stamp_ns));
  h.frame_id(frame_id);
  return h;
}

}  // namespace mri::msg
