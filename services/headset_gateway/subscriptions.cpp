#include "subscriptions.hpp"

#include <algorithm>

namespace mri::gateway {

StreamParams merge(const std::map<std::string, SubscribeOptions>& subs) {
  StreamParams p;
  if (subs.empty()) return p;
  bool first = true;
  for (const auto& [sid, o] : subs) {
    if (first) {
      p.throttle_s = o.throttle_s;
      p.queue_length = o.queue_length;
      p.delta = o.delta;
      first = false;
    } else {
      p.throttle_s = std::min(p.throttle_s, o.throttle_s);
      p.queue_length = std::min(p.queue_length, o.queue_length);
      p.delta = p.delta && o.delta;  // one that wants the whole set gets it
    }
    if (o.fragment_size > 0) p.fragment_size = p.fragment_size == 0 ? o.fragment_size : std::min(p.fragment_size, o.fragment_size);
    p.compression = std::max(p.compression, o.compression);  // none < cbor < cbor-raw
  }
  return p;
}

Admit admit(const StreamParams& p, double last_sent_s, double now_s) {
  if (p.throttle_s <= 0 || now_s - last_sent_s >= p.throttle_s) return Admit::send;
  return p.queue_length > 0 ? Admit::queue : Admit::drop;
}

}  // namespace mri::gateway
