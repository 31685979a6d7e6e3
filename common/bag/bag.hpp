// Recording pipeline topics into MCAP files in the ros2 profile, and playing them back onto DDS.
//
// A recording holds, per topic, a channel named by its ROS topic name (/mri/robot/odometry) with
// message encoding cdr, the schema of its type (ros2msg, pkg/msg/Type, with every dependency's
// definition) and its QoS as rosbag2 writes it (offered_qos_profiles); each message is the sample's
// bytes exactly as they came off the wire, logged at its arrival on the pipeline's clock and
// published at the writer's source timestamp. The recorder writes on a thread of its own, through a
// bounded queue, and closes a chunk after a second without messages, so that a recorder killed at any
// time leaves a file readable up to about a second before.
#pragma once

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "clock/clock.hpp"
#include "dds/raw.hpp"
#include "mcap/mcap.hpp"

namespace mri::bag {

// rosbag2's offered_qos_profiles (a YAML list of one profile, enums as numbers, as Humble writes them)
// for a writer's QoS, and the QoS read back from it. qos_from_yaml() throws std::runtime_error
// naming what it cannot read.
std::string offered_qos_yaml(const eprosima::fastdds::dds::DataWriterQos& qos);
eprosima::fastdds::dds::DataWriterQos qos_from_yaml(const std::string& yaml);

struct RecordOptions {
  mcap::WriterOptions mcap;
  std::size_t max_queue_bytes = 64 << 20;  // samples waiting for the file; beyond, new ones are dropped and counted
  double idle_flush_s = 1.0;               // a chunk is closed after this long without messages
  int history_depth = 100;                 // the readers of small samples keep this many (large: their profile's)
  // Topics (relative names) kept at most this often; the newest sample skipped is written at close
  // when it is newer than the last one kept. Absent: every sample.
  std::map<std::string, double> max_rate_hz;
  // Topics whose newest sample only is written, at close (the end state of a run's map).
  std::vector<std::string> final_only;
  // Metadata records written before any message (where a run's time starts, its namespace).
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;
};

struct RecordStats {
  std::uint64_t messages = 0, bytes = 0, dropped = 0;
  std::size_t queued_bytes_max = 0;
};

class Recorder {
 public:
  // Starts recording `topics` of participant's namespace into path. Throws std::runtime_error when
  // the file cannot be written.
  Recorder(dds::Participant& participant, const std::vector<const dds::TopicRow*>& topics, const std::string& path, const Clock& clock,
           const RecordOptions& options = {});
  ~Recorder();  // close()
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // A metadata record (written after what is queued now).
  void metadata(const std::string& name, const std::map<std::string, std::string>& values);
  // Stops the readers, writes what is queued and finishes the file.
  void close();
  RecordStats stats() const;
  // The DDS reader of one recorded topic (relative name); zeros when it is not recorded.
  dds::ReaderStats reader_stats(const std::string& topic) const;

 private:
  struct Item {
    std::uint16_t channel = 0;
    std::uint64_t log_ns = 0, publish_ns = 0;
    std::vector<std::uint8_t> bytes;
    std::string meta_name;  // a metadata record instead of a message when not empty
    std::map<std::string, std::string> meta;
  };
  void run();
  void push(Item item);
  // A topic kept at a rate or only at the end: the newest sample not written yet.
  struct Held {
    std::uint64_t period_ns = 0;  // 0: final only
    std::uint64_t last_kept_ns = 0;
    bool kept_any = false;
    std::optional<Item> newest;
  };

  const Clock& clock_;
  RecordOptions options_;
  std::unique_ptr<mcap::Writer> writer_;
  std::vector<std::unique_ptr<dds::RawReader>> readers_;
  std::vector<std::string> reader_topics_;
  std::map<std::uint16_t, Held> held_;  // by channel, under mutex_
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Item> queue_;  // under mutex_
  std::size_t queued_bytes_ = 0;
  RecordStats stats_;
  bool stop_ = false;
  bool closed_ = false;
  std::thread thread_;
};

struct PlayOptions {
  double rate = 1.0;                // 2: twice as fast; 0: as fast as possible
  std::vector<std::string> topics;  // ROS names or names relative to the recorded namespace; empty: all
  bool loop = false;
  std::string ns;                   // play into this namespace instead of the recorded one ("" keeps it)
  double wait_for_readers_s = 2.0;  // before the first message, wait this long for readers to match
};

struct PlayStats {
  std::uint64_t messages = 0, skipped = 0;  // skipped: channels of no known type or not selected
  int loops = 0;
};

// Republishes a recording with its recorded timing (scaled by rate) and each channel's recorded QoS.
// progress(done_s, total_s) is called about once a second; stop() ends it early. Throws
// std::runtime_error for a file it cannot read.
PlayStats play(dds::Participant& participant, const std::string& path, const PlayOptions& options, const std::atomic<bool>& stop,
               const std::function<void(double, double)>& progress = {});

}  // namespace mri::bag
