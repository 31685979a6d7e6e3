// A ROS 2 node's participant as rmw_fastrtps makes it, written against Fast DDS directly (none of
// the project's DDS layer): Fast DDS's stock QoS and transports (UDPv4 with multicast discovery and
// shared memory), or, as under ROS_LOCALHOST_ONLY=1, UDPv4 on loopback alone. ROS_DISCOVERY_SERVER
// is followed by Fast DDS itself, as in ROS 2.
//   ros2_peer stock|localhost <namespace> [seconds]
// It reads ros_discovery_info (the graph cache's view: which nodes), publishes a goal on
// <ns>/planning/goal (reliable, transient local: what `ros2 topic pub --qos-durability
// transient_local` makes) and reads <ns>/diagnostics back, where the planner counts the goals it
// took. It prints one JSON line: the nodes it saw, the services it heard, and the planner's count.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <set>
#include <sstream>
#include <thread>

#include "dds/raw.hpp"
#include "dds/ros_graph.hpp"
#include "mri_msgs/msg/GoalPubSubTypes.h"
#include "mri_msgs/msg/ServiceStatusPubSubTypes.h"

using namespace eprosima::fastdds::dds;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: ros2_peer stock|localhost <namespace> [seconds]\n";
    return 64;
  }
  const std::string mode = argv[1], ns = argv[2];
  const double seconds = argc > 3 ? std::atof(argv[3]) : 10;
  const char* domain_env = std::getenv("ROS_DOMAIN_ID");
  const int domain = domain_env ? std::atoi(domain_env) : 0;
  DomainParticipantQos q = PARTICIPANT_QOS_DEFAULT;
  q.name("ros2_peer");
  const std::string enclave = "enclave=/;";
  q.user_data().data_vec(std::vector<eprosima::fastrtps::rtps::octet>(enclave.begin(), enclave.end()));
  if (mode == "localhost") {
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.emplace_back("127.0.0.1");
    q.transport().user_transports.push_back(udp);
    q.transport().use_builtin_transports = false;
  } else if (mode != "stock") {
    std::cerr << "ros2_peer: stock or localhost, not " << mode << "\n";
    return 64;
  }
  auto* factory = DomainParticipantFactory::get_instance();
  DomainParticipant* p = factory->create_participant(domain, q);
  if (!p) return 1;
  Publisher* pub = p->create_publisher(PUBLISHER_QOS_DEFAULT);
  Subscriber* sub = p->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
  auto make_topic = [&](const std::string& name, TopicDataType* type) {
    TypeSupport t(type);
    t.register_type(p);
    return p->create_topic(name, t.get_type_name(), TOPIC_QOS_DEFAULT);
  };
  DataReaderQos latched = DATAREADER_QOS_DEFAULT;
  latched.reliability().kind = RELIABLE_RELIABILITY_QOS;
  latched.durability().kind = TRANSIENT_LOCAL_DURABILITY_QOS;
  latched.history().depth = 100;
  DataReader* graph = sub->create_datareader(
      make_topic(mri::dds::kRosDiscoveryTopic, new mri::dds::RawType(mri::dds::kParticipantEntitiesInfoType, 4096)), latched);
  DataReader* diag = sub->create_datareader(make_topic("rt" + ns + "/diagnostics", new mri_msgs::msg::ServiceStatusPubSubType()), latched);
  DataWriterQos wq = DATAWRITER_QOS_DEFAULT;
  wq.reliability().kind = RELIABLE_RELIABILITY_QOS;
  wq.durability().kind = TRANSIENT_LOCAL_DURABILITY_QOS;
  wq.history().depth = 1;
  DataWriter* goals = pub->create_datawriter(make_topic("rt" + ns + "/planning/goal", new mri_msgs::msg::GoalPubSubType()), wq);
  if (!graph || !diag || !goals) return 1;

  mri_msgs::msg::Goal g;
  g.header().frame_id("world");
  g.goal_id(4242);
  g.action(mri_msgs::msg::Goal_Constants::ACTION_SET);
  g.position().x(1.0);
  g.position().y(0.5);
  g.position().z(1.0);
  goals->write(&g);

  std::set<std::string> nodes, services;
  std::uint64_t planner_goals = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < deadline) {
    SampleInfo info;
    mri::dds::RawSample raw;
    while (graph->take_next_sample(&raw, &info) == ReturnCode_t::RETCODE_OK) {
      mri::dds::ParticipantEntities e;
      if (info.valid_data && mri::dds::parse_participant_entities_info_cdr(raw.bytes, mri::dds::GidLayout::humble, e))
        for (const auto& n : e.nodes) nodes.insert(n.ns + "/" + n.name);
    }
    mri_msgs::msg::ServiceStatus d;
    while (diag->take_next_sample(&d, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      services.insert(d.service());
      if (d.service() == "planning")
        for (const auto& c : d.counters())
          if (c.name() == "goals") planner_goals = std::max<std::uint64_t>(planner_goals, c.value());
    }
    if (planner_goals > 0 && nodes.count(ns + "/planning")) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  auto list = [](const auto& set) {
    std::ostringstream o;
    o << "[";
    bool first = true;
    for (const auto& x : set) {
      o << (first ? "" : ",") << '"' << x << '"';
      first = false;
    }
    return o.str() + "]";
  };
  std::cout << "{\"mode\":\"" << mode << "\",\"nodes\":" << list(nodes) << ",\"services\":" << list(services)
            << ",\"planner_goals\":" << planner_goals << "}" << std::endl;
  p->delete_contained_entities();
  factory->delete_participant(p);
  return 0;
}
