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

#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

#include "dds/dds_config.hpp"
#include "dds/qos.hpp"
#include "util/counters.hpp"

namespace mri::dds {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Loads a Fast DDS XML profile file once per process; throws DdsError when it does not parse.
void load_profiles(const std::string& path);

// The first participant id from `first` on whose two unicast shared-memory ports (metatraffic and
// user data) have no file in shm_dir, or -1 when every id of the domain has one.
int fresh_participant_id(int domain_id, const eprosima::fastrtps::rtps::PortParameters& ports, const std::string& shm_dir,
                         int first = 0);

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

  eprosima::fastdds::dds::DataWriterQos writer_qos(QosProfile profile) const;
  eprosima::fastdds::dds::DataReaderQos reader_qos(QosProfile profile) const;

 private:
  void enable_security(eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& identity) const;
  DdsConfig config_;
  Counters* counters_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::unique_ptr<eprosima::fastdds::dds::DomainParticipantListener> own_listener_;  // with DDS Security: logs authentication
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace mri::dds
