// Who receives what: the rosbridge subscriptions of every client, kept apart by their ids and merged
// per client and topic as rosbridge merges them. Two subscribe ops of one client to one topic (two
// roslib Topic objects) make one stream that carries each message once; the stream takes the
// smallest throttle_rate, the smallest queue_length and fragment_size, and the strongest compression
// of its subscriptions (cbor-raw, then cbor, then none), and ends when the last of them is
// unsubscribed. A client that asks for positions in SR gets a stream of its own for that frame.
// No sockets and no DDS here.
#pragma once

#include <cstddef>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "rosbridge.hpp"

namespace mri::gateway {

struct SubscribeOptions {
  std::string sid;  // the subscribe op's id ("" when it had none)
  double throttle_s = 0;
  int queue_length = 0;
  Compression compression = Compression::none;
  std::size_t fragment_size = 0;  // 0: never fragment
  bool in_sr = false;
  bool delta = true;  // map/voxels
};

// What a stream sends: the merge of its subscriptions' options.
struct StreamParams {
  double throttle_s = 0;
  int queue_length = 0;
  Compression compression = Compression::none;
  std::size_t fragment_size = 0;
  bool delta = true;
};

// One client's stream of one topic in one frame. Payload: what the node keeps per stream (its
// pending messages, the voxels the client holds).
template <class Payload>
struct Stream {
  int client = 0;
  std::string topic;
  bool in_sr = false;
  std::map<std::string, SubscribeOptions> subscriptions;  // by sid
  StreamParams params;
  double last_sent_s = -1e18;
  Payload payload;
};

StreamParams merge(const std::map<std::string, SubscribeOptions>& subscriptions);

// rosbridge's rule for one message on a throttled stream: send it now, keep it for later (a queue
// of at most queue_length, the oldest dropped), or drop it.
enum class Admit { send, queue, drop };
Admit admit(const StreamParams& params, double last_sent_s, double now_s);

// The messages a throttled stream holds back (queue_length > 0), and when the next of them is due.
template <class Msg>
class HeldBack {
 public:
  // A message at now_s: true when it goes now (nothing held and the throttle allows it); else it is
  // held (the oldest dropped beyond queue_length) or dropped, as admit() says.
  bool offer(const StreamParams& p, double last_sent_s, double now_s, Msg m) {
    const Admit a = held_.empty() ? admit(p, last_sent_s, now_s) : Admit::queue;
    if (a == Admit::send) return true;
    if (a == Admit::queue && p.queue_length > 0) {
      held_.push_back(std::move(m));
      while (held_.size() > static_cast<std::size_t>(p.queue_length)) held_.pop_front();
    }
    return false;
  }
  // When the oldest held message may go (s); +infinity when none is held.
  double due_s(const StreamParams& p, double last_sent_s) const {
    return held_.empty() ? std::numeric_limits<double>::infinity() : last_sent_s + p.throttle_s;
  }
  // The oldest held message when it is due at now_s.
  std::optional<Msg> take(const StreamParams& p, double last_sent_s, double now_s) {
    if (held_.empty() || now_s - last_sent_s < p.throttle_s) return std::nullopt;
    Msg m = std::move(held_.front());
    held_.pop_front();
    return m;
  }
  std::size_t size() const { return held_.size(); }

 private:
  std::deque<Msg> held_;
};

template <class Payload>
class Subscriptions {
 public:
  explicit Subscriptions(std::size_t max_per_client) : max_per_client_(max_per_client) {}

  // Adds (or, for a sid the stream has, replaces) a subscription. nullptr when the client has
  // max_per_client subscriptions already. created: the stream is new.
  Stream<Payload>* subscribe(int client, const std::string& topic, const SubscribeOptions& o, bool& created) {
    created = false;
    Key k{client, topic, o.in_sr};
    auto it = streams_.find(k);
    const bool known_sid = it != streams_.end() && it->second->subscriptions.count(o.sid);
    if (!known_sid && count(client) >= max_per_client_) return nullptr;
    if (it == streams_.end()) {
      auto s = std::make_shared<Stream<Payload>>();
      s->client = client;
      s->topic = topic;
      s->in_sr = o.in_sr;
      it = streams_.emplace(k, std::move(s)).first;
      created = true;
    }
    it->second->subscriptions[o.sid] = o;
    it->second->params = merge(it->second->subscriptions);
    return it->second.get();
  }
  // Ends the subscription sid of client on topic (in either frame), or all of them when sid is
  // empty, as rosbridge does. Returns how many ended.
  std::size_t unsubscribe(int client, const std::string& topic, const std::string& sid) {
    std::size_t ended = 0;
    for (const bool sr : {false, true}) {
      auto it = streams_.find(Key{client, topic, sr});
      if (it == streams_.end()) continue;
      auto& subs = it->second->subscriptions;
      if (sid.empty()) {
        ended += subs.size();
        subs.clear();
      } else {
        ended += subs.erase(sid);
      }
      if (subs.empty()) streams_.erase(it);
      else it->second->params = merge(subs);
    }
    return ended;
  }
  void remove_client(int client) {
    for (auto it = streams_.begin(); it != streams_.end();) it = it->first.client == client ? streams_.erase(it) : std::next(it);
  }
  // The streams of a topic, for fan-out.
  std::vector<Stream<Payload>*> of_topic(const std::string& topic) {
    std::vector<Stream<Payload>*> out;
    for (auto& [k, s] : streams_)
      if (k.topic == topic) out.push_back(s.get());
    return out;
  }
  std::vector<Stream<Payload>*> all() {
    std::vector<Stream<Payload>*> out;
    for (auto& [k, s] : streams_) out.push_back(s.get());
    return out;
  }
  // Streams of a topic in W and in SR, and those that want cbor-raw.
  struct Counts {
    int world = 0, sr = 0, raw = 0;
  };
  Counts counts(const std::string& topic) const {
    Counts c;
    for (const auto& [k, s] : streams_) {
      if (k.topic != topic) continue;
      (k.in_sr ? c.sr : c.world)++;
      if (s->params.compression == Compression::cbor_raw) ++c.raw;
    }
    return c;
  }
  // The subscriptions a client holds, over all its streams.
  std::size_t count(int client) const {
    std::size_t n = 0;
    for (const auto& [k, s] : streams_)
      if (k.client == client) n += s->subscriptions.size();
    return n;
  }
  std::size_t streams() const { return streams_.size(); }

 private:
  struct Key {
    int client;
    std::string topic;
    bool in_sr;
    bool operator<(const Key& o) const { return std::tie(client, topic, in_sr) < std::tie(o.client, o.topic, o.in_sr); }
  };
  std::size_t max_per_client_;
  std::map<Key, std::shared_ptr<Stream<Payload>>> streams_;
};

}  // namespace mri::gateway
