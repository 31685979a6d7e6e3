// Real processes talking over real Fast DDS through common/dds.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "process.hpp"

namespace md = mri::dds;
namespace topics = mri::dds::topics;
using mri::test::bin_dir;
using mri::test::eventually;
using mri::test::Process;
using mri::test::test_env;
using namespace std::chrono_literals;

namespace {
std::unique_ptr<Process> peer(std::vector<std::string> args) {
  args.insert(args.begin(), bin_dir() + "/mri_dds_peer");
  return std::make_unique<Process>(args, test_env());
}

// Collects the sequence numbers (header.frame_id) of every sample of a topic.
template <class Msg>
struct Collector {
  std::mutex mutex;
  std::vector<long> seqs;
  md::Reader<Msg> reader;
  Collector(md::Participant& p, const md::TopicDef<Msg>& topic)
      : reader(p, topic, [this](const Msg& m, const auto&) {
          std::lock_guard<std::mutex> lock(mutex);
          seqs.push_back(std::stol(m.header().frame_id()));
        }) {}
  std::size_t count() {
    std::lock_guard<std::mutex> lock(mutex);
    return seqs.size();
  }
  std::vector<long> all() {
    std::lock_guard<std::mutex> lock(mutex);
    return seqs;
  }
};

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST(DdsProcesses, ControlProfileIsReliableAndOrdered) {
  md::Participant p(mri::test::dds_config(), "test");
  Collector<mri_msgs::msg::Setpoint> c(p, topics::control_setpoint);
  auto pub = peer({"setpoint", "--rate", "200", "--count", "200"});
  // Keep-last-1: a reader that falls behind sees the newest sample (a setpoint superseded before it
  // was read is not worth acting on), but reliability means the newest always arrives, in order.
  ASSERT_TRUE(eventually([&] { const auto s = c.all(); return !s.empty() && s.back() == 199; }, 20s))
      << c.count() << "\n" << pub->output();
  const auto seqs = c.all();
  EXPECT_TRUE(std::is_sorted(seqs.begin(), seqs.end()));
  EXPECT_EQ(std::set<long>(seqs.begin(), seqs.end()).size(), seqs.size());  // no duplicates
  EXPECT_GT(seqs.size(), 100u);
  EXPECT_EQ(c.reader.stats().sample_lost, 0u);
  EXPECT_EQ(pub->wait(), 0);
}

TEST(DdsProcesses, StateProfileDeliversTheStream) {
  md::Participant p(mri::test::dds_config(), "test");
  Collector<nav_msgs::msg::Odometry> c(p, topics::robot_odometry);
  auto pub = peer({"odometry", "--rate", "100", "--count", "100"});
  EXPECT_EQ(pub->wait(), 0) << pub->output();
  // Best effort on one host loses nothing in practice; the profile only promises the newest.
  EXPECT_GT(c.count(), 50u);
  const auto seqs = c.all();
  EXPECT_TRUE(std::is_sorted(seqs.begin(), seqs.end()));
}

TEST(DdsProcesses, CommandProfileReachesALateJoiningProcess) {
  auto pub = peer({"goal", "--count", "3", "--rate", "100", "--wait-match", "0", "--stay", "30"});
  ASSERT_TRUE(pub->wait_for_output("done 3", 10s)) << pub->output();
  md::Participant p(mri::test::dds_config(), "late");
  md::Reader<mri_msgs::msg::Goal> r(p, topics::planning_goal);
  std::optional<mri_msgs::msg::Goal> got;
  ASSERT_TRUE(eventually([&] { return (got = r.take()).has_value(); }, 10s));
  EXPECT_EQ(got->goal_id(), 3u);
}

// Participant::rejoin() leaves the domain and joins it again with every endpoint made anew (what the
// DDS Security audit does when a handshake never finished); remake() makes one endpoint anew (what it
// does with an endpoint a remote never matched). Either side may do either: the reader hears the
// writer again, a transient-local writer offers its last sample again, and new samples flow.
TEST(DdsProcesses, AParticipantThatRejoinsOrAnEndpointMadeAnewIsHeardAgainWithItsLatchedSample) {
  md::Participant writer_side(mri::test::dds_config(), "rejoin_writer");
  md::Participant reader_side(mri::test::dds_config(), "rejoin_reader");
  md::Writer<mri_msgs::msg::Goal> writer(writer_side, topics::planning_goal);
  md::Reader<mri_msgs::msg::Goal> reader(reader_side, topics::planning_goal);
  auto next_goal = [&](std::uint32_t after) {
    std::optional<std::uint32_t> got;
    eventually([&] {
      while (auto g = reader.take())
        if (g->goal_id() > after || !got) got = g->goal_id();
      return got && *got > after;
    }, 10s);
    return got.value_or(0);
  };
  mri_msgs::msg::Goal goal;
  ASSERT_TRUE(writer.wait_for_matched(1, 10s));
  goal.goal_id(1);
  writer.write(goal);
  EXPECT_EQ(next_goal(0), 1u);

  writer_side.rejoin();
  // The new writer's history holds goal 1 again: the reader, for which it is a new writer, gets it.
  std::optional<mri_msgs::msg::Goal> again;
  ASSERT_TRUE(eventually([&] { return (again = reader.take()).has_value(); }, 10s)) << "the latched goal was not offered again";
  EXPECT_EQ(again->goal_id(), 1u);
  ASSERT_TRUE(writer.wait_for_matched(1, 10s));
  goal.goal_id(2);
  writer.write(goal);
  EXPECT_EQ(next_goal(1), 2u);

  reader_side.rejoin();
  ASSERT_TRUE(eventually([&] { return (again = reader.take()).has_value(); }, 10s)) << "the new reader did not get the latched goal";
  EXPECT_EQ(again->goal_id(), 2u);
  goal.goal_id(3);
  writer.write(goal);
  EXPECT_EQ(next_goal(2), 3u);

  // One endpoint made anew, as the audit does with one that a remote has not matched.
  reader_side.remake(&reader);
  ASSERT_TRUE(eventually([&] { return (again = reader.take()).has_value(); }, 10s)) << "the remade reader did not get the latched goal";
  EXPECT_EQ(again->goal_id(), 3u);
  writer_side.remake(&writer);
  ASSERT_TRUE(eventually([&] { return (again = reader.take()).has_value(); }, 10s)) << "the remade writer did not offer its goal again";
  EXPECT_EQ(again->goal_id(), 3u);
  goal.goal_id(4);
  ASSERT_TRUE(writer.wait_for_matched(1, 10s));
  writer.write(goal);
  EXPECT_EQ(next_goal(3), 4u);
  EXPECT_EQ(writer.matched(), 1);
  EXPECT_EQ(reader.matched(), 1);
}

// Perception is best effort (keep last 2): a busy machine may drop a cloud, and that is the profile's
// choice. What must hold: 2 MB samples get through at the camera's rate, whole, once each, and
// nearly all of them.
TEST(DdsProcesses, TwoMegabyteCloudsAtThirtyHertzArriveWholeAndNearlyAll) {
  md::Participant p(mri::test::dds_config(), "test");
  Collector<mri_msgs::msg::SensorCloud> c(p, topics::robot_points);
  auto pub = peer({"cloud", "--rate", "30", "--count", "90", "--bytes", "2000000"});
  EXPECT_EQ(pub->wait(60s), 0) << pub->output();
  eventually([&] { return c.count() == 90; }, 5s);
  const auto seqs = c.all();
  EXPECT_GE(seqs.size(), 81u) << "received " << seqs.size() << " of 90";
  EXPECT_EQ(std::set<long>(seqs.begin(), seqs.end()).size(), seqs.size()) << "a cloud arrived twice";
}

TEST(DdsProcesses, KilledControlWriterIsReportedAsLivelinessLost) {
  md::Participant p(mri::test::dds_config(), "test");
  std::atomic<bool> lost{false};
  std::atomic<long long> lost_at_ns{0};
  md::ReaderEvents ev;
  ev.on_liveliness_changed = [&](bool alive, int) {
    if (!alive && !lost.exchange(true))
      lost_at_ns = std::chrono::steady_clock::now().time_since_epoch().count();
  };
  md::Reader<mri_msgs::msg::Setpoint> r(p, topics::control_setpoint, ev);
  auto pub = peer({"setpoint", "--rate", "100", "--count", "0"});
  ASSERT_TRUE(eventually([&] { return r.stats().alive_writers == 1; }, 10s)) << pub->output();
  std::this_thread::sleep_for(300ms);
  const auto killed = std::chrono::steady_clock::now();
  pub->signal(SIGKILL);
  // The participant lease (20 s by default) would also end the match; the control profile's
  // liveliness lease must report it, so within a few leases, and not before one has run out.
  const auto control_qos = p.reader_qos(md::QosProfile::control);
  const auto& lease = control_qos.liveliness().lease_duration;
  const double lease_s = lease.seconds + lease.nanosec * 1e-9;
  ASSERT_GT(lease_s, 0.0);
  ASSERT_LT(lease_s, 5.0);
  const auto bound = std::chrono::milliseconds(static_cast<long>(lease_s * 5 * 1000));  // 1.5 s for 0.3 s
  ASSERT_TRUE(eventually([&] { return lost.load(); }, bound)) << "no liveliness loss within five leases";
  const double delay_s = static_cast<double>(lost_at_ns.load() - killed.time_since_epoch().count()) * 1e-9;
  std::printf("liveliness lost reported %.3f s after SIGKILL (lease %.3f s)\n", delay_s, lease_s);
  // The last write (each asserts liveliness) came just before the kill, so the loss is reported a
  // lease after it; half a lease allows a writer that stalled before the kill, and is still well
  // past the control profile's 100 ms deadline, which is another event.
  EXPECT_GE(delay_s, lease_s * 0.5) << "reported long before the lease ran out";
  EXPECT_EQ(r.stats().alive_writers, 0);
  EXPECT_GE(r.stats().liveliness_lost, 1u);
}

TEST(MriTool, TopicListShowsRos2NamesAndTypes) {
  auto pub = peer({"setpoint", "--rate", "50", "--count", "0", "--wait-match", "0"});
  ASSERT_TRUE(pub->wait_for_output("matched", 10s));
  Process list({bin_dir() + "/mri", "topic", "list", "--wait", "5"}, test_env());
  ASSERT_EQ(list.wait(), 0) << list.output();
  const std::string out = list.output();
  EXPECT_NE(out.find(mri::test::test_namespace() + "/control/setpoint"), std::string::npos) << out;
  EXPECT_NE(out.find("mri_msgs::msg::dds_::Setpoint_"), std::string::npos) << out;
  EXPECT_NE(out.find("mri_msgs/msg/Setpoint"), std::string::npos) << out;
  EXPECT_NE(out.find("reliable volatile"), std::string::npos) << out;
}

TEST(MriTool, TopicEchoPrintsReadableSamples) {
  auto pub = peer({"setpoint", "--rate", "50", "--count", "0", "--wait-match", "0"});
  ASSERT_TRUE(pub->wait_for_output("matched", 10s));
  Process echo({bin_dir() + "/mri", "topic", "echo", "control/setpoint", "--count", "2", "--wait", "5"}, test_env());
  ASSERT_EQ(echo.wait(), 0) << echo.output();
  const std::string out = echo.output();
  EXPECT_NE(out.find("position:\n  x: "), std::string::npos) << out;
  EXPECT_NE(out.find("yaw_rate_rad_s: 0"), std::string::npos) << out;
  EXPECT_NE(out.find("---"), std::string::npos);
}

TEST(MriTool, TopicEchoPrintsLargeSequencesShortened) {
  auto pub = peer({"cloud", "--rate", "10", "--count", "0", "--wait-match", "0", "--bytes", "1200"});
  ASSERT_TRUE(pub->wait_for_output("matched", 10s));
  Process echo({bin_dir() + "/mri", "topic", "echo", "robot/points", "--count", "1", "--wait", "5"}, test_env());
  ASSERT_EQ(echo.wait(), 0) << echo.output();
  const std::string out = echo.output();
  EXPECT_NE(out.find("# 1200 elements"), std::string::npos) << out;
  EXPECT_NE(out.find("name: 'x'"), std::string::npos) << out;
}

TEST(MriTool, TopicHzReportsRateJitterAndSize) {
  auto pub = peer({"setpoint", "--rate", "50", "--count", "0", "--wait-match", "0"});
  ASSERT_TRUE(pub->wait_for_output("matched", 10s));
  Process hz({bin_dir() + "/mri", "topic", "hz", "control/setpoint", "--duration", "2.5", "--wait", "5"}, test_env());
  ASSERT_EQ(hz.wait(), 0) << hz.output();
  const std::string out = hz.output();
  const auto pos = out.find("overall average rate: ");
  ASSERT_NE(pos, std::string::npos) << out;
  const double rate = std::stod(out.substr(pos + 22));
  EXPECT_GT(rate, 0.0);
  EXPECT_NE(out.find("jitter (std dev)"), std::string::npos);
  EXPECT_NE(out.find("mean size 108 B"), std::string::npos) << out;  // a Setpoint is 108 bytes of CDR
}

TEST(MriTool, EchoOfAnAbsentTopicFailsClearly) {
  Process echo({bin_dir() + "/mri", "topic", "echo", "nothing/here", "--wait", "1"}, test_env());
  EXPECT_EQ(echo.wait(), 2);
  EXPECT_NE(echo.output().find("no writer of"), std::string::npos);
}

// A set of service configs whose map/local does not cover the planner's horizon is refused by the
// command a user runs before flying, naming both keys; the shipped set passes.
TEST(MriTool, ConfigCheckRefusesAMapThatDoesNotCoverTheHorizonNamingBothKeys) {
  Process ok({bin_dir() + "/mri", "config", "check", std::string(MRI_SOURCE_DIR) + "/config"}, test_env());
  EXPECT_EQ(ok.wait(), 0) << ok.output();
  const std::string dir = ::testing::TempDir() + "config_check_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/mapping.yaml") << "mapping:\n  local_radius_m: 3.0\n";
  std::ofstream(dir + "/planning.yaml") << "planning:\n  horizon_m: 3.0\n";
  Process bad({bin_dir() + "/mri", "config", "check", dir}, test_env());
  EXPECT_NE(bad.wait(), 0) << bad.output();
  EXPECT_NE(bad.output().find("mapping.local_radius_m = 3 does not cover planning.horizon_m = 3"), std::string::npos)
      << bad.output();
  std::filesystem::remove_all(dir);
}

// An interrupted campaign resumes where it stopped: the episodes already in episodes.jsonl are kept,
// a line cut short by the stop runs again, and the summary equals that of an uninterrupted run. A
// campaign of other settings is refused.
TEST(MriTool, AnInterruptedCampaignResumesToTheSameResult) {
  const std::string base = ::testing::TempDir() + "campaign_" + std::to_string(::getpid());
  const std::string whole = base + "/whole", cut = base + "/cut";
  std::filesystem::create_directories(cut);
  const std::vector<std::string> args{bin_dir() + "/mri", "campaign", "--episodes", "3", "--seed", "11", "--jobs", "1"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = args;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  Process full(with({"--out", whole}), test_env());
  ASSERT_LE(full.wait(120s), 1) << full.output();  // 1: an episode collided, which the campaign test judges
  std::vector<std::string> lines;
  {
    std::ifstream in(whole + "/episodes.jsonl");
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  ASSERT_EQ(lines.size(), 4u);  // the header and three episodes
  {
    std::ofstream out(cut + "/episodes.jsonl");
    out << lines[0] << "\n" << lines[1] << "\n" << lines[2].substr(0, lines[2].size() / 2) << "\n";
  }
  Process resumed(with({"--out", cut, "--resume"}), test_env());
  ASSERT_LE(resumed.wait(120s), 1) << resumed.output();
  EXPECT_NE(resumed.output().find("resuming: 1 of 3 episodes done already, 1 unreadable lines skipped"), std::string::npos)
      << resumed.output();
  auto episodes = [](const std::string& dir) {
    std::ifstream in(dir + "/campaign.json");
    nlohmann::json j = nlohmann::json::parse(in);
    std::vector<nlohmann::json> out;
    for (auto e : j.at("episode_results")) {
      e.erase("cpu_s");  // the one figure that differs between two runs
      out.push_back(e);
    }
    return out;
  };
  const auto a = episodes(whole), b = episodes(cut);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a, b);

  Process other({bin_dir() + "/mri", "campaign", "--episodes", "4", "--seed", "11", "--out", cut, "--resume"}, test_env());
  EXPECT_EQ(other.wait(), 64);
  EXPECT_NE(other.output().find("is of another campaign"), std::string::npos) << other.output();
  std::filesystem::remove_all(base);
}

TEST(ServiceRunner, BadConfigExitsWith78AndOneLine) {
  const auto bad_range = write_file("probe_range.yaml", "probe:\n  required_key_max: 11\n");
  Process a({bin_dir() + "/mri_probe_service", "--config", bad_range}, test_env());
  EXPECT_EQ(a.wait(), 78);
  EXPECT_EQ(a.output(), "probe: config error: " + bad_range + ": probe.required_key_max: must be in [0, 10], got 11\n");

  const auto unknown = write_file("probe_unknown.yaml", "dds:\n  domainid: 3\n");
  Process b({bin_dir() + "/mri_probe_service", "--config", unknown}, test_env());
  EXPECT_EQ(b.wait(), 78);
  EXPECT_EQ(b.output(), "probe: config error: " + unknown + ": dds.domainid: unknown key\n");

  Process c({bin_dir() + "/mri_probe_service", "--config", "/nonexistent.yaml"}, test_env());
  EXPECT_EQ(c.wait(), 78);

  Process d({bin_dir() + "/mri_probe_service"}, {{"MRI_DOMAIN_ID", "999"}});
  EXPECT_EQ(d.wait(), 78);
  EXPECT_NE(d.output().find("MRI_DOMAIN_ID"), std::string::npos);
}

TEST(ServiceRunner, PublishesDiagnosticsAndStopsOnSigterm) {
  md::Participant p(mri::test::dds_config(), "test");
  md::Writer<mri_msgs::msg::Setpoint> w(p, topics::control_setpoint);
  std::mutex mutex;
  std::vector<mri_msgs::msg::ServiceStatus> statuses;
  md::Reader<mri_msgs::msg::ServiceStatus> r(p, topics::diagnostics, [&](const auto& s, const auto&) {
    std::lock_guard<std::mutex> lock(mutex);
    statuses.push_back(s);
  });
  Process svc({bin_dir() + "/mri_probe_service"}, test_env());
  ASSERT_TRUE(w.wait_for_matched(1, 10s)) << svc.output();
  auto has_counted = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& s : statuses)
      for (const auto& c : s.counters())
        // Keep-last-1 control readers keep the newest: a burst may be counted as fewer samples.
        if (c.name() == "samples_in.control/setpoint" && c.value() >= 1)
          return s.state() == 1 && s.service() == "probe" && s.message() == "probing";
    return false;
  };
  ASSERT_TRUE(eventually([&] {
    w.write(mri_msgs::msg::Setpoint());
    return has_counted();
  }, 15s)) << svc.output() << [&] {
    std::lock_guard<std::mutex> lock(mutex);
    std::string s = std::to_string(statuses.size()) + " statuses; last counters:";
    if (!statuses.empty())
      for (const auto& c : statuses.back().counters()) s += " " + c.name() + "=" + std::to_string(c.value());
    return s;
  }();
  svc.signal(SIGTERM);
  EXPECT_EQ(svc.wait(), 0) << svc.output();
  EXPECT_NE(svc.output().find("stopping on"), std::string::npos);
  EXPECT_TRUE(eventually(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return statuses.back().state() == 3;  // STATE_STOPPING: the last word of a clean stop
      },
      5s));
}

TEST(Launch, RestartsAFailingProcessAndFailsWhenRequiredRunsOut) {
  const auto file = write_file("launch_fail.yaml",
                               "processes:\n"
                               "  - name: crasher\n"
                               "    command: [sh, -c, 'echo hello from crasher; exit 3']\n"
                               "    restart: on-failure\n"
                               "    restart_delay_s: 0.1\n"
                               "    max_restarts: 2\n"
                               "    required: true\n");
  Process launch({bin_dir() + "/mri", "launch", file});
  EXPECT_EQ(launch.wait(30s), 1);
  const std::string out = launch.output();
  std::size_t hellos = 0;
  for (auto pos = out.find("[crasher] hello from crasher"); pos != std::string::npos;
       pos = out.find("[crasher] hello from crasher", pos + 1))
    ++hellos;
  EXPECT_EQ(hellos, 3u) << out;
  EXPECT_NE(out.find("restart 2 of 2"), std::string::npos) << out;
  EXPECT_NE(out.find("required process crasher failed"), std::string::npos) << out;
}

TEST(Launch, ForwardsSigtermAndWaitsForEveryProcess) {
  const auto file = write_file("launch_stop.yaml",
                               "processes:\n"
                               "  - name: probe\n"
                               "    command: [mri_probe_service]\n"
                               "  - name: trapper\n"
                               "    command: [sh, -c, 'trap \"echo got-term; exit 0\" TERM; echo armed; "
                               "while true; do sleep 0.05; done']\n");
  Process launch({bin_dir() + "/mri", "launch", file}, test_env());
  ASSERT_TRUE(launch.wait_for_output("probe ready", 20s)) << launch.output();
  ASSERT_TRUE(launch.wait_for_output("[trapper] armed", 5s)) << launch.output();
  launch.signal(SIGTERM);
  EXPECT_EQ(launch.wait(20s), 0) << launch.output();
  const std::string out = launch.output();
  EXPECT_NE(out.find("[trapper] got-term"), std::string::npos) << out;
  EXPECT_NE(out.find("probe exited with status 0"), std::string::npos) << out;
  EXPECT_NE(out.find("trapper exited with status 0"), std::string::npos) << out;
}

// A launcher killed outright (SIGKILL: no chance to stop anything) takes its processes with it.
TEST(Launch, AKilledLauncherTakesItsProcessesWithIt) {
  const std::string pid_file = ::testing::TempDir() + "launch_orphan_" + std::to_string(::getpid()) + ".pid";
  std::filesystem::remove(pid_file);
  const auto file = write_file("launch_orphan.yaml",
                               "processes:\n"
                               "  - name: sleeper\n"
                               "    command: [sh, -c, 'echo $$ > " + pid_file + "; exec sleep 300']\n");
  Process launch({bin_dir() + "/mri", "launch", file}, test_env());
  long child = 0;
  ASSERT_TRUE(eventually([&] {
    std::ifstream in(pid_file);
    return static_cast<bool>(in >> child) && child > 0;
  }, 10s)) << launch.output();
  // Alive: a process whose /proc entry exists and is not a zombie (an orphan's reaper may be slow).
  auto alive = [](long pid) {
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string line;
    if (!std::getline(stat, line)) return false;
    const auto close = line.rfind(')');
    return close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'Z';
  };
  ASSERT_TRUE(alive(child));
  launch.signal(SIGKILL);
  launch.wait(5s);
  const bool gone = eventually([&] { return !alive(child); }, 5s);
  if (!gone) ::kill(static_cast<pid_t>(child), SIGKILL);
  EXPECT_TRUE(gone) << "process " << child << " outlived its launcher";
  std::filesystem::remove(pid_file);
}

TEST(Launch, RestartsACrashedServiceAndOneThatMissesItsWatchdog) {
  const auto crash_cfg = write_file("probe_crash.yaml", "probe:\n  crash_after_s: 0.5\n");
  const auto stall_cfg = write_file("probe_stall.yaml", "probe:\n  stall_after_s: 0.5\n");
  const auto file = write_file("launch_restart.yaml",
                               "processes:\n"
                               "  - name: crashy\n"
                               "    command: [mri_probe_service, --config, " + crash_cfg + "]\n"
                               "    restart: on-failure\n"
                               "    max_restarts: 1\n"
                               "    restart_delay_s: 0.1\n"
                               "  - name: stally\n"
                               "    command: [mri_probe_service, --config, " + stall_cfg + "]\n"
                               "    restart: on-failure\n"
                               "    max_restarts: 1\n"
                               "    restart_delay_s: 0.1\n"
                               "    watchdog_s: 0.5\n");
  Process launch({bin_dir() + "/mri", "launch", file}, test_env());
  // Both use their one restart, fail again, are not required: the launch ends on its own.
  EXPECT_EQ(launch.wait(60s), 0) << launch.output();
  const std::string out = launch.output();
  EXPECT_NE(out.find("crashy killed by Aborted"), std::string::npos) << out;
  EXPECT_NE(out.find("crashy restarts in"), std::string::npos) << out;
  EXPECT_NE(out.find("stally missed its watchdog"), std::string::npos) << out;
  EXPECT_NE(out.find("stally restarts in"), std::string::npos) << out;
  EXPECT_NE(out.find("stally used all 1 restarts"), std::string::npos) << out;
}

TEST(Launch, BadLaunchFileIsRejectedWithItsKey) {
  const auto file = write_file("launch_bad.yaml", "processes:\n  - name: x\n    command: [true]\n    restart: sometimes\n");
  Process launch({bin_dir() + "/mri", "launch", file});
  EXPECT_EQ(launch.wait(), 78);
  EXPECT_NE(launch.output().find("processes[0].restart: must be one of never, on-failure, always, got 'sometimes'"),
            std::string::npos)
      << launch.output();
}

TEST(Launch, InjectsAFaultAndTheProcessComesBack) {
  const auto cfg = write_file("probe_fault.yaml", "probe: {}\n");
  const auto file = write_file("launch_fault.yaml",
                               "stop_timeout_s: 3\n"
                               "processes:\n"
                               "  - name: victim\n"
                               "    command: [mri_probe_service, --config, " + cfg + "]\n"
                               "    restart: on-failure\n"
                               "    restart_delay_s: 0.2\n"
                               "faults:\n"
                               "  - {at_s: 1.0, kill: victim}\n");
  Process launch({bin_dir() + "/mri", "launch", file}, test_env());
  ASSERT_TRUE(launch.wait_for_output("victim ready again", 20s)) << launch.output();
  launch.signal(SIGTERM);
  EXPECT_EQ(launch.wait(20s), 0) << launch.output();
  const std::string out = launch.output();
  EXPECT_NE(out.find("fault at 1.000000 s: Killed to victim"), std::string::npos) << out;
  EXPECT_NE(out.find("victim killed by Killed"), std::string::npos) << out;
  EXPECT_NE(out.find("victim restarts in"), std::string::npos) << out;
  // A fault naming no process of the file is refused with its key.
  const auto bad = write_file("launch_fault_bad.yaml", "processes:\n  - name: x\n    command: [true]\nfaults:\n  - {at_s: 1, kill: y}\n");
  Process refused({bin_dir() + "/mri", "launch", bad});
  EXPECT_EQ(refused.wait(), 78);
  EXPECT_NE(refused.output().find("faults[0].kill: 'y' is not one of the processes"), std::string::npos) << refused.output();
}

// A run stopped at its time limit fails: the person, stopped by the launcher, exits 0 as any stopped
// service does, and that must not read as a script that ran to its end.
TEST(MriTool, ARunStoppedAtItsTimeLimitIsNotAScriptThatRanToItsEnd) {
  const std::string out = ::testing::TempDir() + "sim_time_limit_" + std::to_string(::getpid());
  Process sim({bin_dir() + "/mri", "sim", "fpvi_force_field", "--out", out, "--port", "0", "--time-limit", "6"}, test_env());
  EXPECT_NE(sim.wait(120s), 0) << sim.output();
  std::ifstream in(out + "/report.json");
  ASSERT_TRUE(in) << sim.output();
  const nlohmann::json report = nlohmann::json::parse(in);
  EXPECT_EQ(report.at("pass"), false);
  std::map<std::string, nlohmann::json> checks;
  for (const auto& c : report.at("checks")) checks[c.at("name").get<std::string>()] = c;
  ASSERT_TRUE(checks.count("finished in time") && checks.count("the person's script ran to its end")) << report.dump(1);
  EXPECT_EQ(checks["finished in time"].at("pass"), false);
  EXPECT_EQ(checks["the person's script ran to its end"].at("pass"), false);
  EXPECT_NE(checks["the person's script ran to its end"].dump().find("stopped at the time limit"), std::string::npos)
      << checks["the person's script ran to its end"].dump();
  std::filesystem::remove_all(out);
}
