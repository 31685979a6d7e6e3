#include "stamp_sync.hpp"

#include <algorithm>

namespace mri::gateway {

const char* to_string(StampVerdict v) {
  switch (v) {
    case StampVerdict::accepted: return "accepted";
    case StampVerdict::unstamped: return "unstamped";
    case StampVerdict::stale: return "stale";
    case StampVerdict::ahead: return "ahead";
    case StampVerdict::out_of_order: return "out_of_order";
  }
  return "?";
}

void StampSync::reset() {
  samples_.clear();
  offset_ns_ = 0;
  have_last_ = false;
  refused_in_a_row_ = 0;
}

void StampSync::restart() {
  reset();
  ++resyncs_;
}

StampVerdict StampSync::map(Nanoseconds stamp_ns, Nanoseconds arrival_ns, Nanoseconds& local_ns) {
  if (stamp_ns <= 0) {
    local_ns = arrival_ns;
    return StampVerdict::unstamped;
  }
  const Nanoseconds d = arrival_ns - stamp_ns;
  if (!samples_.empty()) {
    const bool ahead = d < offset_ns_ - from_seconds(params_.max_ahead_s);
    const bool stale = d > offset_ns_ + from_seconds(params_.max_age_s);
    if (ahead || stale) {
      if (++refused_in_a_row_ < params_.resync_after) return ahead ? StampVerdict::ahead : StampVerdict::stale;
      restart();  // the client's clock stepped: start again from this sample
    }
  }
  refused_in_a_row_ = 0;
  samples_.push_back(d);
  while (samples_.size() > std::max<std::size_t>(1, params_.window)) samples_.pop_front();
  offset_ns_ = *std::min_element(samples_.begin(), samples_.end());
  const Nanoseconds local = stamp_ns + offset_ns_;
  if (have_last_ && local < last_local_ns_) return StampVerdict::out_of_order;
  last_local_ns_ = local;
  have_last_ = true;
  local_ns = local;
  return StampVerdict::accepted;
}

}  // namespace mri::gateway
