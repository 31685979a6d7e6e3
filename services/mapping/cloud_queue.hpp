// The clouds waiting for the map update, from sources that arrive at different rates (the drone's
// camera at 12 Hz, the headset's spatial mapping at 3 Hz). Newest wins within a source: at most
// max_per_source clouds of one source wait, and a newer one drops the oldest. The worker takes them
// from the sources in turn: the oldest waiting cloud of another source than the one it took last, if
// there is one, else the oldest.
//
// Served in arrival order alone, a fast source starves whenever an update takes longer than
// max_per_source of its periods: each newer cloud drops the oldest waiting one, which stood nearest
// the front, and joins at the back again, behind the slow source's clouds. The drone then mapped
// nothing of a room it flew into (2 camera clouds of 1 255 inserted in a 100 s run).
//
// Not thread-safe: the owner guards it. No DDS here.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>

namespace mri::mapping {

template <class Cloud>  // Cloud has a `source` member, comparable with ==
class CloudQueue {
 public:
  explicit CloudQueue(std::size_t max_per_source = 2) : max_per_source_(max_per_source < 1 ? 1 : max_per_source) {}

  // Queues c; true when an older cloud of its source was dropped to make room.
  bool push(Cloud c) {
    std::size_t same = 0;
    for (const Cloud& q : queue_) same += q.source == c.source;
    bool dropped = false;
    if (same >= max_per_source_) {
      for (auto it = queue_.begin(); it != queue_.end(); ++it)
        if (it->source == c.source) {
          queue_.erase(it);
          dropped = true;
          break;
        }
    }
    queue_.push_back(std::move(c));
    return dropped;
  }

  std::optional<Cloud> pop() {
    if (queue_.empty()) return std::nullopt;
    auto next = queue_.begin();
    if (have_last_)
      for (auto it = queue_.begin(); it != queue_.end(); ++it)
        if (!(it->source == last_source_)) {
          next = it;
          break;
        }
    Cloud c = std::move(*next);
    queue_.erase(next);
    last_source_ = c.source;
    have_last_ = true;
    return c;
  }

  bool empty() const { return queue_.empty(); }
  std::size_t size() const { return queue_.size(); }

 private:
  std::size_t max_per_source_;
  std::deque<Cloud> queue_;
  decltype(Cloud::source) last_source_{};
  bool have_last_ = false;
};

}  // namespace mri::mapping
