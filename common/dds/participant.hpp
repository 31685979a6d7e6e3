// RAII DDS participant: one per process, with one publisher and one subscriber.
#pragma once

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "dds/dds_config.hpp"
#include "dds/qos.hpp"
#include "dds/ros_graph.hpp"
#include "util/counters.hpp"

namespace mri::dds {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads a Fast DDS XML profile file once per process; throws DdsError when it does not parse.
void load_profiles(const std::string& path);

// Whether a participant of this QoS has shared memory among its transports (the built-in ones
// include it).
bool uses_shared_memory(const eprosima::fastdds::dds::DomainParticipantQos& qos);

// The first participant id from `first` on whose two unicast shared-memory ports (metatraffic and
// user data) have no file in shm_dir, or -1 when every id of the domain has one.
int fresh_participant_id(int domain_id, const eprosima::fastrtps::rtps::PortParameters& ports, const std::string& shm_dir,
                         int first = 0);

class RawWriter;

class Participant {
 public:
  // name: the participant name seen in discovery. counters: where endpoints count samples and events
  // (may be null). listener: optional discovery listener (used by the `mri` tool).
  Participant(const DdsConfig& config, const std::string& name, Counters* counters = nullptr,
              eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const DdsConfig& config() const { return config_; }
  Counters* counters() const { return counters_; }
  eprosima::fastdds::dds::DomainParticipant* native() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }

  // "control/setpoint" -> "rt/<ns>/control/setpoint".
  std::string wire_name(const std::string& topic) const { return wire_topic_name(config_.ns, topic); }

  // Registers the type (once) and finds or creates the topic with its wire name.
  eprosima::fastdds::dds::Topic* topic(const std::string& wire_name, eprosima::fastdds::dds::TypeSupport type);

  // A local reader or writer as the DDS Security audit sees it: once a second it compares the
  // remote endpoints discovery found on the same topic and type with the ones this one matched, and
  // names each pair still unmatched 5 s after discovery. Endpoints register themselves.
  struct WatchedEndpoint {
    std::string topic;  // wire name
    std::string type;
    bool reader = true;
    std::function<bool(const eprosima::fastrtps::rtps::InstanceHandle_t& remote)> matched;
    std::function<void()> detach;  // rejoin(), remake(): drop the native entity
    std::function<void()> attach;  // rejoin(), remake(): make it again (on the new participant)
    std::function<bool(eprosima::fastrtps::rtps::GUID_t&)> guid;  // the native entity's; false when it has none
  };
  void watch(const void* endpoint, WatchedEndpoint watched);
  void unwatch(const void* endpoint);
  // Endpoints hold this (shared) while they make or delete their native entity; rejoin() holds it
  // alone, so no endpoint is made on a participant that is going away.
  std::shared_lock<std::shared_mutex> entities_lock() { return std::shared_lock<std::shared_mutex>(entities_mutex_); }

  // Leaves the domain and joins it again as a new participant (a new GUID, so every peer
  // authenticates it anew), with every reader and writer made again and each transient-local
  // writer's last sample written again. The DDS Security audit calls it, at most max_rejoins times,
  // when a peer's handshake never finished: Fast DDS 2.9 then leaves the pair deaf for good.
  void rejoin();
  static constexpr int max_rejoins = 3;
  // Makes one watched endpoint anew (a new GUID, matched afresh by every remote), as the audit does
  // with a reader or writer a remote on its topic has not matched; a transient-local writer writes
  // its last sample again. Nothing when `endpoint` is not watched.
  void remake(const void* endpoint);

  // A named profile's QoS. Data sharing is left to Fast DDS (on for bounded types between processes
  // of one host) when the participant has shared memory, and off when it has not: a participant
  // without it (mri_lan: containers) shares no /dev/shm with its peers.
  eprosima::fastdds::dds::DataWriterQos writer_qos(QosProfile profile) const;
  eprosima::fastdds::dds::DataReaderQos reader_qos(QosProfile profile) const;

  // The ROS 2 node this participant stands for (its name made a valid ROS name), and what it
  // publishes on ros_discovery_info now (ros_graph.hpp).
  const std::string& ros_node_name() const { return ros_node_; }
  ParticipantEntities ros_entities();

 private:
  void graph_changed();
  void graph_loop();
  void enable_security(eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& identity) const;
  void create_native();
  DdsConfig config_;
  Counters* counters_;
  std::string name_;
  eprosima::fastdds::dds::DomainParticipantQos qos_;  // as configured, before a participant id is picked
  eprosima::fastdds::dds::DomainParticipantListener* listener_ = nullptr;
  eprosima::fastdds::dds::StatusMask listener_mask_;
  std::shared_mutex entities_mutex_;
  int rejoins_ = 0;  // audit thread only
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::unique_ptr<eprosima::fastdds::dds::DomainParticipantListener> own_listener_;  // with DDS Security: logs authentication
  // With DDS Security: once a second, names the silent peers and the unmatched endpoints, and
  // rejoins or remakes (AuthenticationLog::audit in participant.cpp).
  std::thread audit_thread_;
  std::mutex audit_mutex_;
  std::condition_variable audit_cv_;
  bool stopping_ = false;
  std::mutex watched_mutex_;
  std::map<const void*, WatchedEndpoint> watched_;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::map<std::string, bool> raw_types_;  // type name -> carried raw (under mutex_)
  // ros_discovery_info: published again (debounced) whenever an endpoint comes or goes.
  std::string ros_node_;
  std::thread graph_thread_;
  std::mutex graph_mutex_;
  std::condition_variable graph_cv_;
  bool graph_dirty_ = false, graph_stop_ = false;
  std::unique_ptr<RawWriter> graph_writer_;  // graph thread only
};

}  // namespace mri::dds
