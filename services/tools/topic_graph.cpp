#include "topic_graph.hpp"

#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>

#include <condition_variable>
#include <sstream>

namespace mri::tools {

using eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
using eprosima::fastrtps::rtps::WriterDiscoveryInfo;

namespace {
template <class Guid>
std::string guid_string(const Guid& guid) {
  std::ostringstream out;
  out << guid;
  return out.str();
}
}  // namespace

void TopicGraph::on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*, WriterDiscoveryInfo&& info) {
  const std::string topic = info.info.topicName().to_string();
  const std::string guid = guid_string(info.info.guid());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    TopicInfo& t = topics_[topic];
    t.name = topic;
    if (info.status == WriterDiscoveryInfo::REMOVED_WRITER) {
      t.writers.erase(guid);
    } else {
      EndpointInfo e;
      e.type_name = info.info.typeName().to_string();
      e.reliable = info.info.m_qos.m_reliability.kind == eprosima::fastrtps::RELIABLE_RELIABILITY_QOS;
      e.transient_local = info.info.m_qos.m_durability.kind != eprosima::fastrtps::VOLATILE_DURABILITY_QOS;
      t.type_name = e.type_name;
      t.writers[guid] = e;
    }
  }
  cv_.notify_all();
}

void TopicGraph::on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*, ReaderDiscoveryInfo&& info) {
  const std::string topic = info.info.topicName().to_string();
  const std::string guid = guid_string(info.info.guid());
  std::lock_guard<std::mutex> lock(mutex_);
  TopicInfo& t = topics_[topic];
  t.name = topic;
  if (info.status == ReaderDiscoveryInfo::REMOVED_READER) {
    t.readers.erase(guid);
  } else {
    EndpointInfo e;
    e.type_name = info.info.typeName().to_string();
    e.reliable = info.info.m_qos.m_reliability.kind == eprosima::fastrtps::RELIABLE_RELIABILITY_QOS;
    e.transient_local = info.info.m_qos.m_durability.kind != eprosima::fastrtps::VOLATILE_DURABILITY_QOS;
    if (t.type_name.empty()) t.type_name = e.type_name;
    t.readers[guid] = e;
  }
}

std::vector<TopicInfo> TopicGraph::topics() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<TopicInfo> out;
  for (const auto& [name, info] : topics_)
    if (!info.writers.empty() || !info.readers.empty()) out.push_back(info);
  return out;
}

bool TopicGraph::wait_for_writer(const std::string& wire_name, std::chrono::milliseconds timeout,
                                 TopicInfo& out) const {
  std::unique_lock<std::mutex> lock(mutex_);
  const bool found = cv_.wait_for(lock, timeout, [&] {
    auto it = topics_.find(wire_name);
    return it != topics_.end() && !it->second.writers.empty();
  });
  if (found) out = topics_.at(wire_name);
  return found;
}

}  // namespace mri::tools
