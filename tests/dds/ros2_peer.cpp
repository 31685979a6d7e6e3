// A ROS 2 node's participant as rmw_fastrtps makes it, written against Fast DDS directly (none of
// the project's DDS layer): Fast DDS's stock QoS and transports (UDPv4 with multicast discovery and
// shared memory), or, as under ROS_LOCALHOST_ONLY=1, UDPv4 on loopback alone. ROS_DISCOVERY_SERVER
// is followed by Fast DDS itself, as in ROS 2.
//   ros2_peer stock|localhost <namespace> [seconds]
// It reads ros_discovery_info (the graph cache's view: which nodes), publishes a goal on
// <ns>/planning/goal (reliable, transient local: what `ros2 topic pub --qos-durability
// transient_local` makes) and reads <ns>/diagnostics back, where the planner counts the goals it
// took. It also exchanges large samples with mapping: it publishes odometry and a 480 KB cloud of a wall
// on <ns>/robot/points (best effort, as a camera driver does) and reads <ns>/map/local back, counting
// the local maps that hold the wall. It prints one JSON line: the nodes it saw, the services it heard,
// the planner's count and the local maps with the wall.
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
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <set>
#include <sstream>
#include <thread>

#include "dds/raw.hpp"
#include "dds/ros_graph.hpp"
#include "mri_msgs/msg/GoalPubSubTypes.h"
#include "mri_msgs/msg/LocalMapPubSubTypes.h"
#include "mri_msgs/msg/SensorCloudPubSubTypes.h"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "sensor_cloud.hpp"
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
  DataWriterQos sensor = DATAWRITER_QOS_DEFAULT;
  sensor.reliability().kind = BEST_EFFORT_RELIABILITY_QOS;
  DataWriterQos odom_qos = sensor;
  odom_qos.deadline().period = eprosima::fastrtps::Duration_t(0, 20000000);  // what the pipeline's readers ask for, at least
  DataWriter* clouds = pub->create_datawriter(make_topic("rt" + ns + "/robot/points", new mri_msgs::msg::SensorCloudPubSubType()), sensor);
  DataWriter* odometry = pub->create_datawriter(make_topic("rt" + ns + "/robot/odometry", new nav_msgs::msg::OdometryPubSubType()), odom_qos);
  DataReaderQos best_effort = DATAREADER_QOS_DEFAULT;
  best_effort.reliability().kind = BEST_EFFORT_RELIABILITY_QOS;
  DataReader* local = sub->create_datareader(make_topic("rt" + ns + "/map/local", new mri_msgs::msg::LocalMapPubSubType()), best_effort);
  if (!graph || !diag || !goals || !clouds || !odometry || !local) return 1;

  // A 2 x 2 m wall 2 m ahead of a sensor at 1.2 m, every 1 cm: 40 401 points, x y z float32.
  std::vector<float> xyz;
  for (int i = 0; i <= 200; ++i)
    for (int k = 0; k <= 200; ++k) xyz.insert(xyz.end(), {2.0f, -1.0f + 0.01f * float(i), -1.0f + 0.01f * float(k)});
  mri_msgs::msg::SensorCloud cloud = mri::test::sensor_cloud(xyz, 1, 0, 0, 1.2);
  nav_msgs::msg::Odometry odom;
  odom.header().frame_id("world");
  odom.pose().pose().position().z(1.2);
  odom.pose().pose().orientation().w(1);

  mri_msgs::msg::Goal g;
  g.header().frame_id("world");
  g.goal_id(4242);
  g.action(mri_msgs::msg::Goal_Constants::ACTION_SET);
  g.position().x(1.0);
  g.position().y(0.5);
  g.position().z(1.0);
  goals->write(&g);

  std::set<std::string> nodes, services;
  std::uint64_t planner_goals = 0, local_maps_with_wall = 0;
  int tick = 0;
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
    odometry->write(&odom);
    if (tick++ % 4 == 0) clouds->write(&cloud);
    mri_msgs::msg::LocalMap m;
    while (local->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      bool wall = false;
      const auto& v = m.occupied_xyz();
      for (std::size_t i = 0; i + 2 < v.size() && !wall; i += 3) wall = std::abs(v[i] - 2.0f) < 0.1f && std::abs(v[i + 2] - 1.2f) < 0.9f;
      if (wall) ++local_maps_with_wall;
    }
    if (planner_goals > 0 && nodes.count(ns + "/planning") && local_maps_with_wall > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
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
            << ",\"planner_goals\":" << planner_goals << ",\"local_maps_with_wall\":" << local_maps_with_wall << "}" << std::endl;
  p->delete_contained_entities();
  factory->delete_participant(p);
  return 0;
}
