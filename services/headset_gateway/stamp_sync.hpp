// When a client's measurement was taken, on the gateway's clock.
//
// A headset stamps each marker pose (header.stamp) on its own clock, whose epoch and offset the
// gateway does not know. Every sample pairs that stamp with the gateway's arrival time; since
// transport only ever adds delay, the smallest arrival - stamp over a window is the clocks' offset
// plus the fastest delivery, and stamp + that offset is the measurement's time on the gateway's clock,
// up to the fastest delivery. Network jitter then no longer enters the marker filter as motion.
//
// A sample is refused when its own arrival - stamp says it was delayed by more than max_age_s beyond
// the fastest (it is stale), when it says it arrived before it was stamped by more than max_ahead_s (a
// clock stepped forward), or when it maps to a time before the previous sample (out of order).
// resync_after refusals in a row of the first two kinds mean the client's clock stepped: the window
// starts again from that sample. A message without a stamp (0) is taken at its arrival.
#pragma once

#include <cstddef>
#include <deque>

#include "clock/clock.hpp"

namespace mri::gateway {

struct StampSyncParams {
  std::size_t window = 200;   // samples the offset is the minimum of
  double max_age_s = 0.25;    // delayed more than this beyond the fastest delivery: stale
  double max_ahead_s = 0.05;  // arrived this much "before" it was stamped: the client's clock jumped
  int resync_after = 10;      // refusals in a row that restart the window
};

enum class StampVerdict { accepted, unstamped, stale, ahead, out_of_order };
const char* to_string(StampVerdict v);

class StampSync {
 public:
  explicit StampSync(StampSyncParams params = {}) : params_(params) {}
  // stamp_ns: the message's stamp on the client's clock (0: none); arrival_ns: when it arrived, on the
  // gateway's clock. On accepted and unstamped, local_ns is the measurement's time on the gateway's
  // clock.
  StampVerdict map(Nanoseconds stamp_ns, Nanoseconds arrival_ns, Nanoseconds& local_ns);
  void reset();
  bool synced() const { return !samples_.empty(); }
  Nanoseconds offset_ns() const { return offset_ns_; }  // gateway - client, fastest delivery included
  int resyncs() const { return resyncs_; }

 private:
  void restart();
  StampSyncParams params_;
  std::deque<Nanoseconds> samples_;  // arrival - stamp
  Nanoseconds offset_ns_ = 0;
  Nanoseconds last_local_ns_ = 0;
  bool have_last_ = false;
  int refused_in_a_row_ = 0;
  int resyncs_ = 0;
};

}  // namespace mri::gateway
