// Untyped DDS writer and reader with counters and event callbacks. Writer<T> and Reader<T> in
// writer.hpp / reader.hpp are the typed faces services use; the `mri` tool uses these directly for
// types it only knows by name.
#pragma once

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <shared_mutex>
#include <string>

#include "dds/participant.hpp"
#include "dds/shared_bound.hpp"
#include "log/log.hpp"

namespace mri::dds {

// What a reader reports besides data. Every callback runs on a DDS thread: keep it short.
struct ReaderEvents {
  std::function<void(std::uint64_t total_missed)> on_deadline_missed;
  // alive: at least one matched writer is alive. Called on every change.
  std::function<void(bool alive, int alive_writers)> on_liveliness_changed;
  std::function<void(std::uint64_t total_lost)> on_sample_lost;
  std::function<void(const std::string& policy)> on_incompatible_qos;
  std::function<void(int matched_writers)> on_matched;
};

struct ReaderStats {
  std::uint64_t received = 0;
  std::uint64_t deadline_missed = 0;
  std::uint64_t liveliness_lost = 0;
  std::uint64_t liveliness_regained = 0;
  std::uint64_t sample_lost = 0;
  std::uint64_t incompatible_qos = 0;
  int matched = 0;
  int alive_writers = 0;
};

// The remote endpoints matched to one local writer or reader: how many, which, and a wait for them.
// Updated from the DDS listener's match status; cleared when the native entity is taken away.
class Matches {
 public:
  using Handle = eprosima::fastrtps::rtps::InstanceHandle_t;
  int count() const { return count_.load(); }
  bool has(const Handle& remote) const;
  // current: the status's current count; change > 0 adds remote, change < 0 removes it.
  void update(int current, int change, const Handle& remote);
  // Matches made before a listener was there, read back from the entity's status.
  void add_early(int current, const Handle& remote);
  void clear();
  bool wait_for(int n, std::chrono::milliseconds timeout) const;

 private:
  std::atomic<int> count_{0};
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::set<Handle> remotes_;  // under mutex_
};

class WriterBase {
 public:
  WriterBase(Participant& participant, const std::string& topic, eprosima::fastdds::dds::TypeSupport type,
             const eprosima::fastdds::dds::DataWriterQos& qos);
  virtual ~WriterBase();
  WriterBase(const WriterBase&) = delete;
  WriterBase& operator=(const WriterBase&) = delete;

  // Publishes one sample; false (and a counted error) when DDS refuses it.
  bool write_untyped(void* sample);
  int matched() const { return matches_.count(); }
  // Waits until at least n readers are matched; false on timeout.
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) const;
  std::uint64_t written() const { return written_.load(); }
  // Blocks until every matched reliable reader acknowledged what was written; false on timeout.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout);
  const std::string& topic_name() const { return topic_; }
  eprosima::fastdds::dds::DataWriter* native() const { return writer_; }

 private:
  class Listener;
  // Participant::rejoin() and remake() take the native writer away and make a new one; a
  // transient-local writer then writes its last sample again, for the late joiners it owes it to.
  void detach();
  void attach();
  Participant& participant_;
  std::string topic_;
  eprosima::fastdds::dds::TypeSupport type_;
  eprosima::fastdds::dds::DataWriterQos qos_;
  bool latched_ = false;
  std::mutex last_mutex_;
  std::unique_ptr<eprosima::fastrtps::rtps::SerializedPayload_t> last_;  // latched_ only, under last_mutex_
  mutable std::shared_mutex native_mutex_;  // shared: writing; unique: swapping writer_
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::unique_ptr<Listener> listener_;
  Matches matches_;
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t>* out_counter_ = nullptr;
  std::atomic<std::uint64_t>* error_counter_ = nullptr;
  std::uint32_t bound_ = 0;  // the type's shared bound (dds/shared_bound.hpp); 0: none
  std::atomic<std::uint64_t>* oversize_counter_ = nullptr;
  log::Throttle oversize_log_{5.0};
};

class ReaderBase {
 public:
  // on_data: called on a DDS thread when samples arrive, serialised (never two at once); it takes the
  // samples with take_untyped(). Empty for take-style readers.
  using DataPump = std::function<void(ReaderBase&)>;
  ReaderBase(Participant& participant, const std::string& topic, eprosima::fastdds::dds::TypeSupport type,
             const eprosima::fastdds::dds::DataReaderQos& qos, DataPump on_data, ReaderEvents events);
  virtual ~ReaderBase();
  ReaderBase(const ReaderBase&) = delete;
  ReaderBase& operator=(const ReaderBase&) = delete;

  // Takes the oldest unread valid sample into `sample` (of the reader's type). False when none.
  bool take_untyped(void* sample, eprosima::fastdds::dds::SampleInfo* info = nullptr);
  ReaderStats stats() const;
  int matched() const { return matches_.count(); }
  bool wait_for_matched(int n, std::chrono::milliseconds timeout) const;
  const std::string& topic_name() const { return topic_; }
  eprosima::fastdds::dds::DataReader* native() const { return reader_; }

 private:
  class Listener;
  // Participant::rejoin() and remake() take the native reader away and make a new one.
  void detach();
  void attach();
  Participant& participant_;
  std::string topic_;
  eprosima::fastdds::dds::TypeSupport type_;
  eprosima::fastdds::dds::DataReaderQos qos_;
  eprosima::fastdds::dds::StatusMask mask_;
  mutable std::shared_mutex native_mutex_;  // shared: taking; unique: swapping reader_
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::unique_ptr<Listener> listener_;
  DataPump on_data_;
  std::mutex pump_mutex_;
  std::atomic<bool> pending_{false};  // samples may be waiting: a pump found another one running
  void pump();
  ReaderEvents events_;
  Matches matches_;
  std::atomic<int> alive_{0};
  std::atomic<std::uint64_t> received_{0}, deadline_missed_{0}, liveliness_lost_{0}, liveliness_regained_{0},
      sample_lost_{0}, incompatible_qos_{0};
  struct CounterRefs {
    std::atomic<std::uint64_t>* in = nullptr;
    std::atomic<std::uint64_t>* deadline = nullptr;
    std::atomic<std::uint64_t>* liveliness_lost = nullptr;
    std::atomic<std::uint64_t>* lost = nullptr;
    std::atomic<std::uint64_t>* incompatible = nullptr;
  } counters_;
  friend class Listener;
};

}  // namespace mri::dds
