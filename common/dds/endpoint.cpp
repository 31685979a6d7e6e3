#include "dds/endpoint.hpp"

#include <algorithm>

#include "log/log.hpp"
#include "ros_types.hpp"

namespace mri::dds {

using namespace eprosima::fastdds::dds;

namespace {
std::atomic<std::uint64_t>* counter(Participant& p, const std::string& name) {
  return p.counters() ? &p.counters()->get(name) : nullptr;
}
void bump(std::atomic<std::uint64_t>* c, std::uint64_t by = 1) {
  if (c) c->fetch_add(by, std::memory_order_relaxed);
}
// The short topic name ("control/setpoint") for counter names, from "rt/<ns>/control/setpoint".
std::string short_name(const Participant& p, const std::string& wire) {
  const std::string prefix = wire_topic_name(p.config().ns, "");
  return wire.rfind(prefix, 0) == 0 ? wire.substr(prefix.size()) : wire;
}
// An endpoint's USER_DATA as ROS 2 from Iron on writes it: "typehash=RIHS01_<hex>;" (REP-2011), from
// the IDL's table; empty for a type the IDL does not have.
std::vector<eprosima::fastrtps::rtps::octet> type_hash_user_data(const std::string& dds_type) {
  const RosType* t = ros_type(dds_type);
  if (!t) return {};
  const std::string text = std::string("typehash=") + t->type_hash + ";";
  return {text.begin(), text.end()};
}
}  // namespace

// ---------------------------------------------------------------------------------------------- matches

bool Matches::has(const Handle& remote) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return remotes_.count(remote) > 0;
}

void Matches::update(int current, int change, const Handle& remote) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    count_.store(current);
    if (change > 0) remotes_.insert(remote);
    if (change < 0) remotes_.erase(remote);
  }
  cv_.notify_all();
}

void Matches::add_early(int current, const Handle& remote) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    count_.store(std::max(count_.load(), current));
    remotes_.insert(remote);
  }
  cv_.notify_all();
}

void Matches::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  count_.store(0);
  remotes_.clear();
}

bool Matches::wait_for(int n, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] { return count_.load() >= n; });
}

// ---------------------------------------------------------------------------------------------- writer

class WriterBase::Listener final : public DataWriterListener {
 public:
  explicit Listener(WriterBase& owner) : owner_(owner) {}
  void on_publication_matched(DataWriter*, const PublicationMatchedStatus& status) override {
    owner_.matches_.update(status.current_count, status.current_count_change, status.last_subscription_handle);
  }
  void on_offered_incompatible_qos(DataWriter*, const OfferedIncompatibleQosStatus& status) override {
    log::warn("writer ", owner_.topic_, ": a reader requested incompatible QoS (policy id ",
              status.last_policy_id, ")");
  }

 private:
  WriterBase& owner_;
};

WriterBase::WriterBase(Participant& participant, const std::string& topic, TypeSupport type,
                       const DataWriterQos& qos)
    : participant_(participant), topic_(topic), type_(type), qos_(qos), listener_(std::make_unique<Listener>(*this)) {
  latched_ = qos.durability().kind == TRANSIENT_LOCAL_DURABILITY_QOS;
  auto entities = participant.entities_lock();
  Topic* t = participant.topic(topic, type);
  qos_.user_data().data_vec(type_hash_user_data(type.get_type_name()));
  writer_ = participant.publisher()->create_datawriter(t, qos_, listener_.get(), StatusMask::all());
  if (!writer_) throw DdsError("cannot create writer on '" + topic + "' (inconsistent QoS, or DDS Security does not permit it)");
  const std::string name = short_name(participant, topic);
  out_counter_ = counter(participant, "samples_out." + name);
  error_counter_ = counter(participant, "write_errors." + name);
  bound_ = shared_bound_bytes(type.get_type_name().c_str());
  if (bound_ > 0) oversize_counter_ = counter(participant, "samples_oversize." + name);
  Participant::WatchedEndpoint watched{topic, type.get_type_name(), false, nullptr, nullptr, nullptr, nullptr};
  watched.matched = [this](const eprosima::fastrtps::rtps::InstanceHandle_t& remote) { return matches_.has(remote); };
  watched.guid = [this](eprosima::fastrtps::rtps::GUID_t& g) {
    std::shared_lock<std::shared_mutex> lock(native_mutex_);
    if (!writer_) return false;
    g = writer_->guid();
    return true;
  };
  watched.detach = [this] { detach(); };
  watched.attach = [this] { attach(); };
  participant.watch(this, std::move(watched));
}

WriterBase::~WriterBase() {
  auto entities = participant_.entities_lock();
  participant_.unwatch(this);
  if (writer_) {
    writer_->set_listener(nullptr);
    participant_.publisher()->delete_datawriter(writer_);
  }
}

void WriterBase::detach() {
  DataWriter* old = nullptr;
  {
    std::unique_lock<std::shared_mutex> lock(native_mutex_);
    std::swap(old, writer_);
  }
  if (old) {
    old->set_listener(nullptr);
    participant_.publisher()->delete_datawriter(old);
  }
  matches_.clear();
}

void WriterBase::attach() {
  Topic* t = participant_.topic(topic_, type_);
  DataWriter* made = participant_.publisher()->create_datawriter(t, qos_, listener_.get(), StatusMask::all());
  if (!made) {
    log::error("writer ", topic_, ": cannot be made again after the participant rejoined; it stays silent");
    return;
  }
  std::unique_lock<std::shared_mutex> lock(native_mutex_);
  writer_ = made;
  std::lock_guard<std::mutex> last(last_mutex_);
  if (!last_) return;
  void* sample = type_->createData();
  if (type_.deserialize(last_.get(), sample)) writer_->write(sample);
  type_->deleteData(sample);
}

bool WriterBase::write_untyped(void* sample) {
  if (bound_ > 0) {
    const std::uint32_t size = type_.get_serialized_size_provider(sample)();
    if (size > bound_) {
      bump(error_counter_);
      bump(oversize_counter_);
      unsigned long long held = 0;
      if (oversize_log_.allow(&held))
        log::error("writer ", topic_, ": a sample of ", size, " bytes is over its type's bound of ", bound_,
                   " bytes (dds/shared_bound.hpp) and is not sent", held ? " (" + std::to_string(held) + " more since the last report)" : "");
      return false;
    }
  }
  std::shared_lock<std::shared_mutex> lock(native_mutex_);
  if (!writer_ || !writer_->write(sample)) {
    bump(error_counter_);
    return false;
  }
  if (latched_) {
    // Kept serialised, to be written again after a rejoin.
    std::lock_guard<std::mutex> last(last_mutex_);
    const uint32_t size = type_.get_serialized_size_provider(sample)();
    if (!last_ || last_->max_size < size) last_ = std::make_unique<eprosima::fastrtps::rtps::SerializedPayload_t>(size);
    if (!type_.serialize(sample, last_.get())) last_.reset();
  }
  written_.fetch_add(1, std::memory_order_relaxed);
  bump(out_counter_);
  return true;
}

bool WriterBase::wait_for_acknowledgments(std::chrono::milliseconds timeout) {
  const auto ms = timeout.count();
  const eprosima::fastrtps::Duration_t d(static_cast<int32_t>(ms / 1000), static_cast<uint32_t>((ms % 1000) * 1000000));
  std::shared_lock<std::shared_mutex> lock(native_mutex_);
  return writer_ && writer_->wait_for_acknowledgments(d) == ReturnCode_t::RETCODE_OK;
}

bool WriterBase::wait_for_matched(int n, std::chrono::milliseconds timeout) const { return matches_.wait_for(n, timeout); }

// ---------------------------------------------------------------------------------------------- reader

class ReaderBase::Listener final : public DataReaderListener {
 public:
  explicit Listener(ReaderBase& owner) : owner_(owner) {}

  void on_data_available(DataReader*) override { owner_.pump(); }

  void on_subscription_matched(DataReader*, const SubscriptionMatchedStatus& status) override {
    owner_.matches_.update(status.current_count, status.current_count_change, status.last_publication_handle);
    if (owner_.events_.on_matched) owner_.events_.on_matched(status.current_count);
  }

  void on_requested_deadline_missed(DataReader*, const RequestedDeadlineMissedStatus& status) override {
    owner_.deadline_missed_.fetch_add(1);
    bump(owner_.counters_.deadline);
    if (owner_.events_.on_deadline_missed) owner_.events_.on_deadline_missed(static_cast<std::uint64_t>(status.total_count));
  }

  void on_liveliness_changed(DataReader*, const LivelinessChangedStatus& status) override {
    owner_.alive_.store(status.alive_count);
    if (status.not_alive_count_change > 0) {
      owner_.liveliness_lost_.fetch_add(static_cast<std::uint64_t>(status.not_alive_count_change));
      bump(owner_.counters_.liveliness_lost, static_cast<std::uint64_t>(status.not_alive_count_change));
    }
    // A writer that comes back after being lost: alive again while not-alive writers went down.
    if (status.alive_count_change > 0 && status.not_alive_count_change < 0) owner_.liveliness_regained_.fetch_add(1);
    if (owner_.events_.on_liveliness_changed)
      owner_.events_.on_liveliness_changed(status.alive_count > 0, status.alive_count);
  }

  void on_sample_lost(DataReader*, const SampleLostStatus& status) override {
    owner_.sample_lost_.fetch_add(static_cast<std::uint64_t>(status.total_count_change));
    bump(owner_.counters_.lost, static_cast<std::uint64_t>(status.total_count_change));
    if (owner_.events_.on_sample_lost) owner_.events_.on_sample_lost(static_cast<std::uint64_t>(status.total_count));
  }

  void on_requested_incompatible_qos(DataReader*, const RequestedIncompatibleQosStatus& status) override {
    owner_.incompatible_qos_.fetch_add(1);
    bump(owner_.counters_.incompatible);
    const std::string policy = std::to_string(status.last_policy_id);
    log::warn("reader ", owner_.topic_, ": a writer offers incompatible QoS (policy id ", policy, ")");
    if (owner_.events_.on_incompatible_qos) owner_.events_.on_incompatible_qos(policy);
  }

 private:
  ReaderBase& owner_;
};

ReaderBase::ReaderBase(Participant& participant, const std::string& topic, TypeSupport type,
                       const DataReaderQos& qos, DataPump on_data, ReaderEvents events)
    : participant_(participant),
      topic_(topic),
      type_(type),
      qos_(qos),
      listener_(std::make_unique<Listener>(*this)),
      on_data_(std::move(on_data)),
      events_(std::move(events)) {
  const std::string name = short_name(participant, topic);
  counters_.in = counter(participant, "samples_in." + name);
  counters_.deadline = counter(participant, "deadline_missed." + name);
  counters_.liveliness_lost = counter(participant, "liveliness_lost." + name);
  counters_.lost = counter(participant, "samples_lost." + name);
  counters_.incompatible = counter(participant, "incompatible_qos." + name);
  mask_ = StatusMask::all();
  if (!on_data_) mask_ >> StatusMask::data_available();
  auto entities = participant.entities_lock();
  Topic* t = participant.topic(topic, type);
  // Created without a listener, then given one once reader_ is set: a callback never sees a half-built reader.
  qos_.user_data().data_vec(type_hash_user_data(type.get_type_name()));
  reader_ = participant.subscriber()->create_datareader(t, qos_, nullptr, StatusMask::none());
  if (!reader_) throw DdsError("cannot create reader on '" + topic + "' (inconsistent QoS, or DDS Security does not permit it)");
  Participant::WatchedEndpoint watched{topic, type.get_type_name(), true, nullptr, nullptr, nullptr, nullptr};
  watched.matched = [this](const eprosima::fastrtps::rtps::InstanceHandle_t& remote) { return matches_.has(remote); };
  watched.guid = [this](eprosima::fastrtps::rtps::GUID_t& g) {
    std::shared_lock<std::shared_mutex> lock(native_mutex_);
    if (!reader_) return false;
    g = reader_->guid();
    return true;
  };
  watched.detach = [this] { detach(); };
  watched.attach = [this] { attach(); };
  participant.watch(this, std::move(watched));
  reader_->set_listener(listener_.get(), mask_);
  // Matches made before the listener was set (a writer in this participant, say) are read back here.
  SubscriptionMatchedStatus matched;
  if (reader_->get_subscription_matched_status(matched) == ReturnCode_t::RETCODE_OK && matched.current_count > 0)
    matches_.add_early(matched.current_count, matched.last_publication_handle);
  entities.unlock();
  // Samples that arrived before the listener was set (a latched sample, say) are pumped now.
  if (on_data_) pump();
}

ReaderBase::~ReaderBase() {
  auto entities = participant_.entities_lock();
  participant_.unwatch(this);
  if (reader_) {
    reader_->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(reader_);
  }
}

void ReaderBase::detach() {
  DataReader* old = nullptr;
  {
    std::unique_lock<std::shared_mutex> lock(native_mutex_);
    std::swap(old, reader_);
  }
  if (old) {
    old->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(old);
  }
  matches_.clear();
  alive_.store(0);
}

void ReaderBase::attach() {
  Topic* t = participant_.topic(topic_, type_);
  DataReader* made = participant_.subscriber()->create_datareader(t, qos_, nullptr, StatusMask::none());
  if (!made) {
    log::error("reader ", topic_, ": cannot be made again after the participant rejoined; it stays deaf");
    return;
  }
  {
    std::unique_lock<std::shared_mutex> lock(native_mutex_);
    reader_ = made;
  }
  made->set_listener(listener_.get(), mask_);
  if (on_data_) pump();
}

void ReaderBase::pump() {
  if (!on_data_) return;
  // Fast DDS calls on_data_available with the reader's own lock held, and taking a sample takes that
  // lock. A pump that waited here for another pump (the one the constructor runs, say) while holding
  // it would deadlock with that pump's take. So a pump that finds another one running leaves it a
  // note and returns; the running one takes what came, and looks again after it has let go.
  pending_.store(true);
  for (;;) {
    std::unique_lock<std::mutex> lock(pump_mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    while (pending_.exchange(false)) on_data_(*this);
    lock.unlock();
    if (!pending_.load()) return;
  }
}

bool ReaderBase::take_untyped(void* sample, SampleInfo* info) {
  SampleInfo local;
  SampleInfo* i = info ? info : &local;
  std::shared_lock<std::shared_mutex> lock(native_mutex_);
  if (!reader_) return false;
  while (reader_->take_next_sample(sample, i) == ReturnCode_t::RETCODE_OK) {
    if (i->valid_data) {
      received_.fetch_add(1, std::memory_order_relaxed);
      bump(counters_.in);
      return true;
    }
  }
  return false;
}

ReaderStats ReaderBase::stats() const {
  ReaderStats s;
  s.received = received_.load();
  s.deadline_missed = deadline_missed_.load();
  s.liveliness_lost = liveliness_lost_.load();
  s.liveliness_regained = liveliness_regained_.load();
  s.sample_lost = sample_lost_.load();
  s.incompatible_qos = incompatible_qos_.load();
  s.matched = matches_.count();
  s.alive_writers = alive_.load();
  return s;
}

bool ReaderBase::wait_for_matched(int n, std::chrono::milliseconds timeout) const { return matches_.wait_for(n, timeout); }

}  // namespace mri::dds
