// What DDS discovery says about the topics on a domain: writers, readers, types and QoS.
#pragma once

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

namespace mri::tools {

struct EndpointInfo {
  std::string type_name;
  bool reliable = false;
  bool transient_local = false;
};

struct TopicInfo {
  std::string name;  // wire name, "rt/mri/control/setpoint"
  std::string type_name;
  std::map<std::string, EndpointInfo> writers;  // by GUID
  std::map<std::string, EndpointInfo> readers;
};

class TopicGraph final : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;

  std::vector<TopicInfo> topics() const;
  // Waits until a writer of `wire_name` is known; false on timeout.
  bool wait_for_writer(const std::string& wire_name, std::chrono::milliseconds timeout, TopicInfo& out) const;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  std::map<std::string, TopicInfo> topics_;
};

}  // namespace mri::tools
