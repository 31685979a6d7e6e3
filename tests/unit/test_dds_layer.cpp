// The DDS layer within one process: type names, profiles, counters, events.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "dds/ros_graph.hpp"
#include "process.hpp"
#include "ros_types.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::eventually;


TEST(DdsTypes, RegisteredNamesAreRos2) {
  EXPECT_EQ(std::string(md::PubSubTypeOf<nav_msgs::msg::Odometry>::type().getName()), "nav_msgs::msg::dds_::Odometry_");
  EXPECT_EQ(std::string(md::PubSubTypeOf<sensor_msgs::msg::PointCloud2>::type().getName()),
            "sensor_msgs::msg::dds_::PointCloud2_");
  EXPECT_EQ(std::string(md::PubSubTypeOf<geometry_msgs::msg::PoseStamped>::type().getName()),
            "geometry_msgs::msg::dds_::PoseStamped_");
  EXPECT_EQ(std::string(md::PubSubTypeOf<octomap_msgs::msg::Octomap>::type().getName()),
            "octomap_msgs::msg::dds_::Octomap_");
  EXPECT_EQ(std::string(md::PubSubTypeOf<mri_msgs::msg::Setpoint>::type().getName()), "mri_msgs::msg::dds_::Setpoint_");
}

TEST(DdsTypes, QuaternionDefaultsToIdentityAsInRos2) {
  geometry_msgs::msg::Quaternion q;
  EXPECT_EQ(q.w(), 1.0);
  EXPECT_EQ(q.x(), 0.0);
}

TEST(DdsTypes, Ros2FieldLayoutOfTimeAndHeaderSerialises) {
  // builtin_interfaces/Time is int32 sec + uint32 nanosec: 8 bytes of CDR after the 4-byte encapsulation.
  std_msgs::msg::Header h;
  h.stamp().sec(1);
  h.stamp().nanosec(2);
  h.frame_id("world");
  md::PubSubTypeOf<std_msgs::msg::Header>::type type;
  const uint32_t size = type.getSerializedSizeProvider(&h)();
  // 4 encapsulation + 8 time + 4 length + "world\0" (6) = 22
  EXPECT_EQ(size, 22u);
}

namespace {
// Collects the USER_DATA of every participant it discovers, by name.
class UserDataSpy : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex);
    const auto& data = info.info.m_userData;
    seen[info.info.m_participantName.to_string()] = std::string(data.begin(), data.end());
  }
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex);
    const auto& data = info.info.m_qos.m_userData;
    writers[info.info.topicName().to_string()] = std::string(data.begin(), data.end());
  }
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex);
    const auto& data = info.info.m_qos.m_userData;
    readers[info.info.topicName().to_string()] = std::string(data.begin(), data.end());
  }
  std::mutex mutex;
  std::map<std::string, std::string> seen, writers, readers;
};
}  // namespace

TEST(DdsLayer, ParticipantsCarryTheRos2EnclaveInTheirUserData) {
  // What another participant learns in discovery: the rmw_fastrtps form, "enclave=/;".
  UserDataSpy spy;
  md::Participant watcher(mri::test::dds_config(), "watcher", nullptr, &spy);
  md::Participant service(mri::test::dds_config(), "mapping");
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(spy.mutex);
    return spy.seen.count("mapping") > 0;
  }));
  std::lock_guard<std::mutex> lock(spy.mutex);
  EXPECT_EQ(spy.seen["mapping"], "enclave=/;");
}

TEST(DdsLayer, EndpointsCarryTheirTypeHashInTheirUserData) {
  // REP-2011, as ROS 2 from Iron on announces it: typehash=RIHS01_<hex>; of the endpoint's type.
  UserDataSpy spy;
  md::Participant watcher(mri::test::dds_config(), "watcher", nullptr, &spy);
  md::Participant service(mri::test::dds_config(), "gateway");
  md::Writer<mri_msgs::msg::Goal> w(service, topics::planning_goal);
  md::Reader<mri_msgs::msg::Goal> r(service, topics::planning_goal, [](const mri_msgs::msg::Goal&, const auto&) {});
  const std::string topic = w.topic_name();
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(spy.mutex);
    return spy.writers.count(topic) > 0 && spy.readers.count(topic) > 0;
  }));
  const std::string expected = std::string("typehash=") + md::ros_type("mri_msgs/msg/Goal")->type_hash + ";";
  std::lock_guard<std::mutex> lock(spy.mutex);
  EXPECT_EQ(spy.writers[topic], expected);
  EXPECT_EQ(spy.readers[topic], expected);
}

namespace {
md::Guid guid(std::uint8_t first, std::uint32_t entity) {
  md::Guid g{};
  for (int i = 0; i < 12; ++i) g[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(first + i);
  for (int i = 0; i < 4; ++i) g[static_cast<std::size_t>(12 + i)] = static_cast<std::uint8_t>(entity >> (24 - 8 * i));
  return g;
}
md::ParticipantEntities one_node() {
  md::ParticipantEntities p;
  p.participant = guid(0x01, 0x000001c1);
  p.nodes.push_back({"/mri", "mapping", {guid(0x01, 0x00000107)}, {guid(0x01, 0x00000203)}});
  return p;
}
std::vector<std::uint8_t> gid_bytes(md::Guid g, std::size_t size) {
  std::vector<std::uint8_t> b(g.begin(), g.end());
  b.resize(size, 0);
  return b;
}
// one_node() written out by hand with Gids of gid_size bytes: the header, the participant's Gid, the
// node count, "/mri" (length 5), padding to 4, "mapping" (length 8), then one reader and one writer.
std::vector<std::uint8_t> one_node_cdr(std::size_t gid_size) {
  std::vector<std::uint8_t> expected{0x00, 0x01, 0x00, 0x00};
  auto add = [&](std::vector<std::uint8_t> b) { expected.insert(expected.end(), b.begin(), b.end()); };
  add(gid_bytes(guid(0x01, 0x000001c1), gid_size));
  add({1, 0, 0, 0, 5, 0, 0, 0, '/', 'm', 'r', 'i', 0, 0, 0, 0, 8, 0, 0, 0, 'm', 'a', 'p', 'p', 'i', 'n', 'g', 0});
  add({1, 0, 0, 0});
  add(gid_bytes(guid(0x01, 0x00000107), gid_size));
  add({1, 0, 0, 0});
  add(gid_bytes(guid(0x01, 0x00000203), gid_size));
  return expected;
}
}  // namespace

TEST(RosGraph, ParticipantEntitiesInfoIsTheCdrRos2ReadsInHumbleLayout) {
  // Worked by hand, XCDR1 little endian, alignment counted after the 4-byte encapsulation header:
  // the participant's Gid (char[24]: the GUID, then 8 zeros) at 0; the node count at 24; the
  // namespace "/mri" (length 5 with its zero) at 28..36; 3 bytes of padding; "mapping" (length 8) at
  // 40..51; the readers (1, then a Gid) at 52..79; the writers at 80..107. 112 bytes in all.
  const std::vector<std::uint8_t> expected = one_node_cdr(24);
  ASSERT_EQ(expected.size(), 112u);
  EXPECT_EQ(md::participant_entities_info_cdr(one_node(), md::GidLayout::humble), expected);
}

TEST(RosGraph, ParticipantEntitiesInfoIsTheCdrRos2ReadsInJazzyLayout) {
  // char[16]: the count at 16, "/mri" at 20..28, padding to 32, "mapping" at 32..43, the readers at
  // 44..63, the writers at 64..83. 88 bytes in all.
  const std::vector<std::uint8_t> expected = one_node_cdr(16);
  ASSERT_EQ(expected.size(), 88u);
  EXPECT_EQ(md::participant_entities_info_cdr(one_node(), md::GidLayout::jazzy), expected);
}

TEST(RosGraph, ParticipantEntitiesInfoReadsBackAndRefusesWhatIsMalformed) {
  for (const md::GidLayout layout : {md::GidLayout::humble, md::GidLayout::jazzy}) {
    const std::vector<std::uint8_t> cdr = md::participant_entities_info_cdr(one_node(), layout);
    md::ParticipantEntities back;
    ASSERT_TRUE(md::parse_participant_entities_info_cdr(cdr, layout, back));
    EXPECT_EQ(back.participant, one_node().participant);
    ASSERT_EQ(back.nodes.size(), 1u);
    EXPECT_EQ(back.nodes[0].name, "mapping");
    EXPECT_EQ(back.nodes[0].writers, one_node().nodes[0].writers);
    for (std::size_t cut = 0; cut < cdr.size(); ++cut) {  // every truncation is refused
      const std::vector<std::uint8_t> part(cdr.begin(), cdr.begin() + static_cast<long>(cut));
      EXPECT_FALSE(md::parse_participant_entities_info_cdr(part, layout, back)) << cut;
    }
  }
  // A Humble sample read as Jazzy's: the participant's Gid padding lands where the count is.
  md::ParticipantEntities back;
  EXPECT_FALSE(md::parse_participant_entities_info_cdr(md::participant_entities_info_cdr(one_node(), md::GidLayout::humble),
                                                       md::GidLayout::jazzy, back) &&
               back.nodes.size() == 1 && back.nodes[0].name == "mapping");
}

TEST(DdsLayer, TopicsCarryTheNamespaceAndRtPrefix) {
  md::Participant p(mri::test::dds_config(), "layer");
  md::Writer<mri_msgs::msg::Setpoint> w(p, topics::control_setpoint);
  EXPECT_EQ(w.topic_name(), "rt" + mri::test::test_namespace() + "/control/setpoint");
}

TEST(DdsLayer, CallbackReaderGetsSamplesAndCountersCount) {
  mri::Counters counters;
  md::Participant p(mri::test::dds_config(), "layer", &counters);
  std::atomic<int> got{0};
  std::atomic<double> last_x{0};
  md::Reader<mri_msgs::msg::Setpoint> r(p, topics::control_setpoint,
                                         [&](const mri_msgs::msg::Setpoint& s, const auto&) {
                                           last_x = s.position().x();
                                           ++got;
                                         });
  md::Writer<mri_msgs::msg::Setpoint> w(p, topics::control_setpoint);
  ASSERT_TRUE(w.wait_for_matched(1, std::chrono::seconds(5)));
  mri_msgs::msg::Setpoint s;
  // keep last 1: a sample written before the previous one was delivered may replace it, so each one
  // waits for the one before.
  for (int i = 1; i <= 5; ++i) {
    s.position().x(i);
    ASSERT_TRUE(w.write(s));
    ASSERT_TRUE(eventually([&] { return got.load() == i; })) << "sample " << i;
  }
  EXPECT_EQ(last_x.load(), 5.0);
  EXPECT_EQ(counters.value("samples_out.control/setpoint"), 5u);
  EXPECT_EQ(counters.value("samples_in.control/setpoint"), 5u);
}

TEST(DdsLayer, CommandProfileDeliversTheLastSampleToALateJoiner) {
  md::Participant writer_side(mri::test::dds_config(), "writer");
  md::Writer<mri_msgs::msg::Goal> w(writer_side, topics::planning_goal);
  mri_msgs::msg::Goal g;
  for (uint32_t id = 1; id <= 3; ++id) {
    g.goal_id(id);
    w.write(g);
  }
  md::Participant reader_side(mri::test::dds_config(), "reader");
  md::Reader<mri_msgs::msg::Goal> r(reader_side, topics::planning_goal);  // take style
  std::optional<mri_msgs::msg::Goal> got;
  ASSERT_TRUE(eventually([&] { return (got = r.take()).has_value(); }));
  EXPECT_EQ(got->goal_id(), 3u);  // keep last 1
  EXPECT_FALSE(r.take().has_value());
}

TEST(DdsLayer, VolatileProfilesGiveALateJoinerNothingOld) {
  md::Participant p(mri::test::dds_config(), "layer");
  md::Writer<nav_msgs::msg::Odometry> w(p, topics::robot_odometry);
  w.write(nav_msgs::msg::Odometry());
  md::Reader<nav_msgs::msg::Odometry> r(p, topics::robot_odometry);
  ASSERT_TRUE(r.wait_for_matched(1, std::chrono::seconds(5)));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_FALSE(r.take().has_value());
}

TEST(DdsLayer, ControlDeadlineMissIsReported) {
  md::Participant p(mri::test::dds_config(), "layer");
  std::atomic<std::uint64_t> missed{0};
  md::ReaderEvents ev;
  ev.on_deadline_missed = [&](std::uint64_t total) { missed = total; };
  md::Reader<mri_msgs::msg::VirtualForce> r(p, topics::headset_force, ev);
  md::Writer<mri_msgs::msg::VirtualForce> w(p, topics::headset_force);
  ASSERT_TRUE(w.wait_for_matched(1, std::chrono::seconds(5)));
  w.write(mri_msgs::msg::VirtualForce());
  // The control profile's deadline is 100 ms; nothing more is written.
  ASSERT_TRUE(eventually([&] { return missed.load() >= 1; }));
  EXPECT_GE(r.stats().deadline_missed, 1u);
}

TEST(DdsLayer, PerceptionCarriesLargeSamples) {
  md::Participant p(mri::test::dds_config(), "layer");
  std::atomic<std::size_t> bytes{0};
  md::Reader<mri_msgs::msg::SensorCloud> r(p, topics::robot_points,
                                            [&](const mri_msgs::msg::SensorCloud& c, const auto&) {
                                              bytes = c.cloud().data().size();
                                            });
  md::Writer<mri_msgs::msg::SensorCloud> w(p, topics::robot_points);
  ASSERT_TRUE(w.wait_for_matched(1, std::chrono::seconds(5)));
  mri_msgs::msg::SensorCloud c;
  c.cloud().data().assign(2 * 1024 * 1024, 7);
  ASSERT_TRUE(w.write(c));
  ASSERT_TRUE(eventually([&] { return bytes.load() == 2u * 1024 * 1024; }));
}

TEST(DdsLayer, MissingQosFileIsAClearError) {
  md::DdsConfig c = mri::test::dds_config();
  c.qos_file = "/nonexistent/qos.xml";
  try {
    md::Participant p(c, "layer");
    FAIL() << "no error";
  } catch (const md::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/qos.xml"), std::string::npos);
  }
}

TEST(DdsLayer, UnknownParticipantProfileIsAClearError) {
  md::DdsConfig c = mri::test::dds_config();
  c.participant_profile = "no_such_profile";
  EXPECT_THROW(md::Participant(c, "layer"), md::DdsError);
}

#include "dds/raw.hpp"

TEST(DdsRaw, ARawReaderGetsTheBytesOffTheWireAndARawWriterIsReadAsTheType) {
  // Two participants: one participant may not hold two type supports of one type name.
  md::Participant typed(mri::test::dds_config(), "typed");
  md::Participant raw(mri::test::dds_config(), "raw");
  const md::TopicRow* row = md::pipeline_topic("robot/odometry");
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->dds_type, "nav_msgs::msg::dds_::Odometry_");
  std::mutex m;
  std::vector<std::vector<std::uint8_t>> got;
  md::RawReader rr(raw, *row, raw.reader_qos(row->profile), [&](const md::RawSample& s, const auto&) {
    std::lock_guard<std::mutex> lock(m);
    got.push_back(s.bytes);
  });
  md::Writer<nav_msgs::msg::Odometry> w(typed, topics::robot_odometry);
  ASSERT_TRUE(w.wait_for_matched(1, std::chrono::seconds(5)));
  nav_msgs::msg::Odometry o;
  o.header().frame_id("world");
  o.child_frame_id("base_link");
  o.pose().pose().position().x(1.25);
  o.twist().twist().linear().z(-0.5);
  // Best effort: the reader's side of the match may come a little after the writer's, so the same
  // sample goes again until one arrives.
  ASSERT_TRUE(eventually([&] {
    w.write(o);
    std::lock_guard<std::mutex> lock(m);
    return !got.empty();
  }));
  EXPECT_EQ(got[0], md::to_cdr(o));
  // The other way: the bytes written raw arrive as the typed sample.
  md::Reader<nav_msgs::msg::Odometry> tr(typed, topics::robot_odometry);
  md::RawWriter rw(raw, *row, raw.writer_qos(row->profile));
  ASSERT_TRUE(rw.wait_for_matched(1, std::chrono::seconds(5)));
  o.pose().pose().position().x(-3.5);
  std::optional<nav_msgs::msg::Odometry> back;
  ASSERT_TRUE(eventually([&] {
    EXPECT_TRUE(rw.write(md::RawSample{md::to_cdr(o)}));
    return (back = tr.take()).has_value();
  }));
  EXPECT_EQ(back->pose().pose().position().x(), -3.5);
  EXPECT_EQ(back->child_frame_id(), "base_link");
  // Fewer than the 4 bytes of the encapsulation header: refused, not sent.
  EXPECT_FALSE(rw.write(md::RawSample{{0, 1}}));
}

TEST(DdsRaw, AKeyedTypeKeepsItsKeyThroughRawEndpoints) {
  // ServiceStatus is keyed by its service: a raw endpoint of it must be keyed too, or nothing matches.
  md::Participant typed(mri::test::dds_config(), "typed");
  md::Participant raw(mri::test::dds_config(), "raw");
  const md::TopicRow* row = md::pipeline_topic("diagnostics");
  std::mutex m;
  std::vector<std::vector<std::uint8_t>> got;
  md::RawReader rr(raw, *row, raw.reader_qos(row->profile), [&](const md::RawSample& s, const auto&) {
    std::lock_guard<std::mutex> lock(m);
    got.push_back(s.bytes);
  });
  md::Writer<mri_msgs::msg::ServiceStatus> w(typed, topics::diagnostics);
  mri_msgs::msg::ServiceStatus a, b;
  a.service("mapping");
  b.service("planning");
  ASSERT_TRUE(w.write(a));
  ASSERT_TRUE(w.write(b));  // keep last 1 per instance: both stay
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(m);
    return got.size() == 2;
  }));
  // Raw to typed: two instances, each by its key.
  md::Reader<mri_msgs::msg::ServiceStatus> tr(typed, topics::diagnostics);
  md::RawWriter rw(raw, *row, raw.writer_qos(row->profile));
  mri_msgs::msg::ServiceStatus c = a;
  c.message("from raw");
  ASSERT_TRUE(rw.write(md::RawSample{md::to_cdr(c)}));
  std::vector<std::string> messages;
  ASSERT_TRUE(eventually([&] {
    while (auto s = tr.take()) messages.push_back(s->service() + ":" + s->message());
    return std::find(messages.begin(), messages.end(), "mapping:from raw") != messages.end();
  }));
}

TEST(DdsRaw, AParticipantCarriesATypeEitherTypedOrRawAndSaysSo) {
  md::Participant p(mri::test::dds_config(), "both");
  md::Writer<nav_msgs::msg::Odometry> w(p, topics::robot_odometry);
  const md::TopicRow* row = md::pipeline_topic("sim/ground_truth");  // another topic of the same type
  try {
    md::RawReader r(p, *row, p.reader_qos(row->profile), [](const auto&, const auto&) {});
    FAIL() << "a raw reader of a type the participant carries typed";
  } catch (const md::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("already carried typed"), std::string::npos) << e.what();
  }
}

TEST(DdsRaw, EveryPipelineTopicHasItsRosTypeAndSchema) {
  std::set<std::string> names;
  for (const md::TopicRow& r : md::pipeline_topics()) {
    EXPECT_TRUE(names.insert(r.name).second) << r.name;
    const md::RosType* t = md::ros_type(r.dds_type);
    ASSERT_NE(t, nullptr) << r.dds_type;
    EXPECT_NE(std::string(t->schema), "") << r.dds_type;
    EXPECT_GT(r.type_size, 0u) << r.name;
  }
  EXPECT_EQ(names.size(), 20u);
}

TEST(RosGraph, EveryParticipantPublishesItsNodeWithTheGidsOfItsEndpoints) {
  md::Participant node(mri::test::dds_config(), "mapping");
  md::Writer<mri_msgs::msg::LocalMap> w(node, topics::map_local);
  md::Reader<mri_msgs::msg::SensorCloud> r(node, topics::robot_points);
  // A ROS 2 graph cache: a raw reader of ros_discovery_info, as rmw_fastrtps makes it.
  md::Participant spy(mri::test::dds_config(), "spy");
  eprosima::fastdds::dds::DataReaderQos q = eprosima::fastdds::dds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = eprosima::fastdds::dds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = eprosima::fastdds::dds::TRANSIENT_LOCAL_DURABILITY_QOS;
  std::mutex m;
  std::map<std::string, md::ParticipantEntities> seen;  // by node name
  // The topic is outside the rt/ convention: the reader takes the name as it is.
  md::RawReader reader(spy, md::kRosDiscoveryTopic, md::kParticipantEntitiesInfoType, 4096, q, [&](const md::RawSample& s, const auto&) {
    md::ParticipantEntities e;
    ASSERT_TRUE(md::parse_participant_entities_info_cdr(s.bytes, md::GidLayout::humble, e));
    std::lock_guard<std::mutex> lock(m);
    for (const auto& n : e.nodes) seen[n.name] = e;
  });
  auto guid = [](const eprosima::fastrtps::rtps::GUID_t& g) {
    md::Guid out{};
    std::copy(g.guidPrefix.value, g.guidPrefix.value + 12, out.begin());
    std::copy(g.entityId.value, g.entityId.value + 4, out.begin() + 12);
    return out;
  };
  ASSERT_TRUE(eventually([&] {
    std::lock_guard<std::mutex> lock(m);
    auto it = seen.find("mapping");
    return it != seen.end() && it->second.nodes[0].writers.size() == 1 && it->second.nodes[0].readers.size() == 1 && seen.count("spy");
  }));
  std::lock_guard<std::mutex> lock(m);
  const md::ParticipantEntities& e = seen.at("mapping");
  EXPECT_EQ(e.nodes[0].ns, mri::test::test_namespace());
  EXPECT_EQ(e.nodes[0].writers[0], guid(w.native()->guid()));
  EXPECT_EQ(e.nodes[0].readers[0], guid(r.native()->guid()));
  // The participant's GID: its prefix and the participant's entity id 0x000001c1.
  const auto prefix = node.native()->guid().guidPrefix;
  EXPECT_TRUE(std::equal(prefix.value, prefix.value + 12, e.participant.begin()));
  EXPECT_EQ(e.participant[15], 0xc1);
  // The spy is a node too (its own reader of ros_discovery_info is the participant's, not the node's).
  ASSERT_TRUE(seen.count("spy"));
  EXPECT_TRUE(seen.at("spy").nodes[0].readers.empty());
}
