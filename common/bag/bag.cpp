#include "bag/bag.hpp"

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <sstream>
#include <stdexcept>

#include "ros_types.hpp"

namespace mri::bag {

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;

namespace {

// rmw's enums as rosbag2 (Humble) writes them.
constexpr int kKeepLast = 1, kKeepAll = 2;
constexpr int kReliable = 1, kBestEffort = 2;
constexpr int kTransientLocal = 1, kVolatile = 2;
constexpr int kAutomatic = 1, kManualByTopic = 3;

void duration(std::ostringstream& o, const char* name, const Duration_t& d) {
  o << "  " << name << ":\n    sec: " << d.seconds << "\n    nsec: " << d.nanosec << "\n";
}

Duration_t read_duration(const YAML::Node& n, const char* name) {
  const YAML::Node d = n[name];
  if (!d) return eprosima::fastrtps::c_TimeInfinite;
  const std::int64_t sec = d["sec"].as<std::int64_t>();
  const std::uint64_t nsec = d["nsec"].as<std::uint64_t>();
  if (sec >= 0x7fffffff) return eprosima::fastrtps::c_TimeInfinite;
  Duration_t out;
  out.seconds = static_cast<std::int32_t>(sec);
  out.nanosec = static_cast<std::uint32_t>(nsec);
  return out;
}

}  // namespace

std::string offered_qos_yaml(const DataWriterQos& q) {
  std::ostringstream o;
  o << "- history: " << (q.history().kind == KEEP_ALL_HISTORY_QOS ? kKeepAll : kKeepLast) << "\n";
  o << "  depth: " << (q.history().kind == KEEP_ALL_HISTORY_QOS ? 0 : q.history().depth) << "\n";
  o << "  reliability: " << (q.reliability().kind == RELIABLE_RELIABILITY_QOS ? kReliable : kBestEffort) << "\n";
  o << "  durability: " << (q.durability().kind == VOLATILE_DURABILITY_QOS ? kVolatile : kTransientLocal) << "\n";
  duration(o, "deadline", q.deadline().period);
  duration(o, "lifespan", q.lifespan().duration);
  o << "  liveliness: " << (q.liveliness().kind == MANUAL_BY_TOPIC_LIVELINESS_QOS ? kManualByTopic : kAutomatic) << "\n";
  duration(o, "liveliness_lease_duration", q.liveliness().lease_duration);
  o << "  avoid_ros_namespace_conventions: false\n";
  return o.str();
}

DataWriterQos qos_from_yaml(const std::string& yaml) {
  DataWriterQos q = DATAWRITER_QOS_DEFAULT;
  try {
    const YAML::Node list = YAML::Load(yaml);
    if (!list.IsSequence() || list.size() == 0) throw std::runtime_error("offered_qos_profiles: not a list of profiles");
    const YAML::Node n = list[0];
    const int history = n["history"] ? n["history"].as<int>() : kKeepLast;
    q.history().kind = history == kKeepAll ? KEEP_ALL_HISTORY_QOS : KEEP_LAST_HISTORY_QOS;
    q.history().depth = std::max(1, n["depth"] ? n["depth"].as<int>() : 1);
    const int reliability = n["reliability"] ? n["reliability"].as<int>() : kReliable;
    q.reliability().kind = reliability == kBestEffort ? BEST_EFFORT_RELIABILITY_QOS : RELIABLE_RELIABILITY_QOS;
    const int durability = n["durability"] ? n["durability"].as<int>() : kVolatile;
    q.durability().kind = durability == kTransientLocal ? TRANSIENT_LOCAL_DURABILITY_QOS : VOLATILE_DURABILITY_QOS;
    q.deadline().period = read_duration(n, "deadline");
    q.lifespan().duration = read_duration(n, "lifespan");
    const int liveliness = n["liveliness"] ? n["liveliness"].as<int>() : kAutomatic;
    q.liveliness().kind = liveliness == kManualByTopic ? MANUAL_BY_TOPIC_LIVELINESS_QOS : AUTOMATIC_LIVELINESS_QOS;
    q.liveliness().lease_duration = read_duration(n, "liveliness_lease_duration");
    // What Fast DDS needs besides: a reliable writer blocks at most this long on a full history.
    q.reliability().max_blocking_time = Duration_t(0, 100'000'000);
    if (q.liveliness().lease_duration != eprosima::fastrtps::c_TimeInfinite) {
      // Asserted at a third of the lease, as the pipeline's profiles do.
      const double lease = q.liveliness().lease_duration.to_ns() * 1e-9;
      q.liveliness().announcement_period = Duration_t(lease / 3);
    }
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(std::string("offered_qos_profiles: ") + e.what());
  }
  return q;
}

// ------------------------------------------------------------------------------------ recorder

Recorder::Recorder(dds::Participant& participant, const std::vector<const dds::TopicRow*>& topics, const std::string& path,
                   const Clock& clock, const RecordOptions& options)
    : clock_(clock), options_(options), writer_(std::make_unique<mcap::Writer>(path, options.mcap)) {
  std::map<std::string, std::uint16_t> schemas;
  std::vector<std::uint16_t> channels;
  for (const dds::TopicRow* t : topics) {
    const dds::RosType* type = dds::ros_type(t->dds_type);
    if (!type) throw std::runtime_error("no ROS 2 definition of " + t->dds_type);
    auto s = schemas.find(type->ros_name);
    if (s == schemas.end()) s = schemas.emplace(type->ros_name, writer_->add_schema(type->ros_name, "ros2msg", type->schema)).first;
    const std::string wire = participant.wire_name(t->name);
    channels.push_back(writer_->add_channel(s->second, wire.substr(2), "cdr",
                                            {{"offered_qos_profiles", offered_qos_yaml(participant.writer_qos(t->profile))}}));
  }
  for (const auto& [name, values] : options_.metadata) writer_->write_metadata(name, values);
  for (std::size_t i = 0; i < topics.size(); ++i) {
    const std::string name = topics[i]->name;
    if (auto r = options_.max_rate_hz.find(name); r != options_.max_rate_hz.end() && r->second > 0)
      held_[channels[i]].period_ns = static_cast<std::uint64_t>(1e9 / r->second);
    for (const auto& f : options_.final_only)
      if (f == name) held_[channels[i]] = Held{};
  }
  thread_ = std::thread([this] { run(); });
  for (std::size_t i = 0; i < topics.size(); ++i) {
    DataReaderQos q = participant.reader_qos(topics[i]->profile);
    // A deeper history for the small, frequent samples, so a burst waits rather than replacing;
    // the large ones (clouds, maps) keep their profile's, so that the reader's pool stays small.
    const bool large = topics[i]->profile == dds::QosProfile::perception || topics[i]->profile == dds::QosProfile::latched;
    if (!large && q.history().kind == KEEP_LAST_HISTORY_QOS) q.history().depth = std::max(q.history().depth, options_.history_depth);
    const std::uint16_t channel = channels[i];
    reader_topics_.push_back(topics[i]->name);
    readers_.push_back(std::make_unique<dds::RawReader>(participant, *topics[i], q, [this, channel](const dds::RawSample& s, const SampleInfo& info) {
      Item item;
      item.channel = channel;
      item.log_ns = static_cast<std::uint64_t>(clock_.now_ns());
      item.publish_ns = static_cast<std::uint64_t>(info.source_timestamp.to_ns());
      item.bytes = s.bytes;
      push(std::move(item));
    }));
  }
}

Recorder::~Recorder() {
  try {
    close();
  } catch (...) {
  }
}

void Recorder::push(Item item) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) return;
    if (item.meta_name.empty()) {
      auto h = held_.find(item.channel);
      if (h != held_.end()) {
        Held& held = h->second;
        if (held.period_ns == 0 || (held.kept_any && item.log_ns < held.last_kept_ns + held.period_ns)) {
          held.newest = std::move(item);  // written at close, unless a newer one is kept before
          return;
        }
        held.kept_any = true;
        held.last_kept_ns = item.log_ns;
        held.newest.reset();
      }
    }
    if (item.meta_name.empty() && queued_bytes_ + item.bytes.size() > options_.max_queue_bytes) {
      ++stats_.dropped;
      return;
    }
    queued_bytes_ += item.bytes.size();
    stats_.queued_bytes_max = std::max(stats_.queued_bytes_max, queued_bytes_);
    queue_.push_back(std::move(item));
  }
  cv_.notify_one();
}

void Recorder::metadata(const std::string& name, const std::map<std::string, std::string>& values) {
  Item item;
  item.meta_name = name;
  item.meta = values;
  push(std::move(item));
}

void Recorder::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  bool unflushed = false;
  for (;;) {
    if (queue_.empty()) {
      if (stop_) break;
      const bool woke = cv_.wait_for(lock, std::chrono::duration<double>(options_.idle_flush_s), [this] { return stop_ || !queue_.empty(); });
      if (!woke && unflushed) {
        lock.unlock();
        writer_->flush();  // a quiet second: what came so far goes to disk whole
        lock.lock();
        unflushed = false;
      }
      continue;
    }
    Item item = std::move(queue_.front());
    queue_.pop_front();
    queued_bytes_ -= item.bytes.size();
    lock.unlock();
    if (!item.meta_name.empty()) {
      writer_->write_metadata(item.meta_name, item.meta);
    } else {
      writer_->write(item.channel, item.log_ns, item.publish_ns, item.bytes.data(), item.bytes.size());
      unflushed = true;
    }
    lock.lock();
    if (item.meta_name.empty()) {
      ++stats_.messages;
      stats_.bytes += item.bytes.size();
    }
  }
}

void Recorder::close() {
  if (closed_) return;
  closed_ = true;
  readers_.clear();  // no callback runs past here
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // The newest sample of each topic kept at a rate or at the end, after everything else.
    for (auto& [channel, held] : held_)
      if (held.newest) {
        queued_bytes_ += held.newest->bytes.size();
        queue_.push_back(std::move(*held.newest));
        held.newest.reset();
      }
    stop_ = true;
  }
  cv_.notify_one();
  if (thread_.joinable()) thread_.join();
  writer_->close();
}

dds::ReaderStats Recorder::reader_stats(const std::string& topic) const {
  for (std::size_t i = 0; i < readers_.size(); ++i)
    if (reader_topics_[i] == topic) return readers_[i]->stats();
  return {};
}

RecordStats Recorder::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

// ------------------------------------------------------------------------------------ player

namespace {

struct PlayChannel {
  bool selected = false;
  std::unique_ptr<dds::RawWriter> writer;
};

std::string relative_to(const std::string& topic, const std::string& ns) {
  if (ns.size() > 1 && topic.rfind(ns + "/", 0) == 0) return topic.substr(ns.size() + 1);
  return topic.size() > 1 && topic[0] == '/' ? topic.substr(1) : topic;
}

}  // namespace

PlayStats play(dds::Participant& participant, const std::string& path, const PlayOptions& options, const std::atomic<bool>& stop,
               const std::function<void(double, double)>& progress) {
  PlayStats stats;
  // A first pass for the channels and the span of the recording.
  std::map<std::uint16_t, mcap::Channel> channels;
  std::map<std::uint16_t, mcap::Schema> schemas;
  std::string recorded_ns;
  std::uint64_t first = 0, last = 0;
  {
    mcap::Reader r(path);
    mcap::Message m;
    bool any = false;
    while (r.next(m)) {
      if (!any) first = m.log_time_ns;
      any = true;
      first = std::min(first, m.log_time_ns);
      last = std::max(last, m.log_time_ns);
    }
    channels = r.channels();
    schemas = r.schemas();
    for (const auto& md : r.metadata())
      if (md.name == "mri.recording" && md.values.count("namespace")) recorded_ns = md.values.at("namespace");
    if (!any) return stats;
  }
  const double total_s = (last - first) * 1e-9 / (options.rate > 0 ? options.rate : 1.0);
  std::map<std::uint16_t, PlayChannel> out;
  for (const auto& [id, c] : channels) {
    PlayChannel& pc = out[id];
    const std::string rel = relative_to(c.topic, recorded_ns);
    pc.selected = options.topics.empty();
    for (const auto& t : options.topics)
      if (t == c.topic || t == rel) pc.selected = true;
    auto s = schemas.find(c.schema_id);
    const dds::RosType* type = s == schemas.end() ? nullptr : dds::ros_type(s->second.name);
    if (!pc.selected || !type || c.message_encoding != "cdr") {
      pc.selected = false;
      continue;
    }
    std::uint32_t type_size = 4u << 20;
    for (const dds::TopicRow& row : dds::pipeline_topics())
      if (row.dds_type == type->dds_name) type_size = row.type_size;
    auto q = c.metadata.count("offered_qos_profiles") ? qos_from_yaml(c.metadata.at("offered_qos_profiles")) : DATAWRITER_QOS_DEFAULT;
    // The channel's ROS name, or the same name under another namespace.
    const std::string wire = options.ns.empty() ? "rt" + c.topic : dds::wire_topic_name(options.ns, rel);
    pc.writer = std::make_unique<dds::RawWriter>(participant, wire, type->dds_name, type_size, q);
  }
  // Readers that are there match within a discovery round; a late joiner gets what a transient
  // local writer keeps.
  const auto wait_until = std::chrono::steady_clock::now() + std::chrono::duration<double>(options.wait_for_readers_s);
  for (auto& [id, pc] : out)
    if (pc.writer) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(wait_until - std::chrono::steady_clock::now());
      if (left.count() > 0) pc.writer->wait_for_matched(1, left);
    }
  do {
    mcap::Reader r(path);
    mcap::Message m;
    const auto start = std::chrono::steady_clock::now();
    auto next_progress = start;
    while (!stop.load() && r.next(m)) {
      auto it = out.find(m.channel_id);
      if (it == out.end() || !it->second.writer) {
        ++stats.skipped;
        continue;
      }
      if (options.rate > 0) {
        const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                     std::chrono::duration<double>((m.log_time_ns - first) * 1e-9 / options.rate));
        while (!stop.load() && std::chrono::steady_clock::now() < due)
          std::this_thread::sleep_until(std::min(due, std::chrono::steady_clock::now() + std::chrono::milliseconds(100)));
      }
      if (stop.load()) break;
      it->second.writer->write(dds::RawSample{std::move(m.data)});
      ++stats.messages;
      if (progress && std::chrono::steady_clock::now() >= next_progress) {
        progress((m.log_time_ns - first) * 1e-9 / (options.rate > 0 ? options.rate : 1.0), total_s);
        next_progress += std::chrono::seconds(1);
      }
    }
    ++stats.loops;
  } while (options.loop && !stop.load());
  if (progress) progress(total_s, total_s);
  return stats;
}

}  // namespace mri::bag
