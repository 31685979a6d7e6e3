// Pieces of the `mri` tool that need no processes: the shared-memory clean and the launch file's faults.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <utime.h>

#include <filesystem>
#include <fstream>

#include "config/config.hpp"
#include "config/pipeline_check.hpp"
#include "proc_sample.hpp"
#include "config_check.hpp"
#include "launcher.hpp"
#include "sim_plan.hpp"

namespace fs = std::filesystem;

namespace {
void touch_old(const fs::path& p) {
  std::ofstream(p) << std::string(4096, 'x');
  utimbuf old{1000, 1000};  // long ago: not being set up
  ::utime(p.c_str(), &old);
}
}  // namespace

TEST(ShmClean, RemovesWhatNoLiveProcessMapsAndKeepsTheRest) {
  const fs::path dir = fs::path(::testing::TempDir()) / "shm_clean";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // A dead writer's data-sharing segment; a port nobody listens on, with its lock and semaphore;
  // a segment this process maps (alive); a new one (being set up); a file of someone else.
  for (const char* f : {"fast_datasharing_01.0f.aa_0.0.1.4", "fastrtps_port9999", "fastrtps_port9999_el", "sem.fastrtps_port9999_mutex",
                        "fastrtps_live", "fastrtps_live_el", "other_program_segment"})
    touch_old(dir / f);
  std::ofstream(dir / "fastrtps_new") << "x";
  const int fd = ::open((dir / "fastrtps_live").c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  void* map = ::mmap(nullptr, 4096, PROT_READ, MAP_SHARED, fd, 0);
  ASSERT_NE(map, MAP_FAILED);
  EXPECT_EQ(mri::tools::clean_stale_shm(dir.string()), 4);
  EXPECT_FALSE(fs::exists(dir / "fast_datasharing_01.0f.aa_0.0.1.4"));
  EXPECT_FALSE(fs::exists(dir / "fastrtps_port9999"));
  EXPECT_FALSE(fs::exists(dir / "fastrtps_port9999_el"));
  EXPECT_FALSE(fs::exists(dir / "sem.fastrtps_port9999_mutex"));
  EXPECT_TRUE(fs::exists(dir / "fastrtps_live"));
  EXPECT_TRUE(fs::exists(dir / "fastrtps_live_el"));  // its group is in use
  EXPECT_TRUE(fs::exists(dir / "fastrtps_new"));
  EXPECT_TRUE(fs::exists(dir / "other_program_segment"));
  ::munmap(map, 4096);
  ::close(fd);
  EXPECT_EQ(mri::tools::clean_stale_shm(dir.string()), 2);  // no longer mapped: the live pair goes too
}

TEST(LaunchFile, FaultsNameAProcessAndASignal) {
  auto root = mri::config::Node::load_string(
      "processes:\n  - {name: a, command: [true]}\nfaults:\n  - {at_s: 2.5, kill: a, signal: TERM}\n  - {at_s: 4, kill: a}\n", "l.yaml");
  const auto spec = mri::tools::parse_launch(root);
  ASSERT_EQ(spec.faults.size(), 2u);
  EXPECT_EQ(spec.faults[0].at_s, 2.5);
  EXPECT_EQ(spec.faults[0].signal, SIGTERM);
  EXPECT_EQ(spec.faults[1].signal, SIGKILL);
  auto error = [](const std::string& text) -> std::string {
    try {
      mri::tools::parse_launch(mri::config::Node::load_string(text, "l.yaml"));
    } catch (const mri::config::Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error("processes:\n  - {name: a, command: [true]}\nfaults:\n  - {at_s: 1, kill: a, signal: HUP}\n"),
            "l.yaml: faults[0].signal: must be one of KILL, TERM, ABRT, SEGV, got 'HUP'");
  EXPECT_EQ(error("processes:\n  - {name: a, command: [true]}\nfaults:\n  - {at_s: -1, kill: a}\n"),
            "l.yaml: faults[0].at_s: must be in [0, 86400], got -1");
}

// map/local must cover the planner's horizon, its clearance and the drone's motion between two
// map/local updates: 3.0 + (0.2 + 0.05) + 1.5 m/s / 10 Hz = 3.4 m at the shipped settings.
TEST(PipelineConfigs, TheLocalMapMustCoverTheHorizonItsClearanceAndTheMotionBetweenUpdates) {
  mri::config::LocalMapCoverage c;
  c.local_radius_m = 3.4;
  c.local_rate_hz = 10;
  c.horizon_m = 3.0;
  c.clearance_m = 0.25;
  c.max_speed_m_s = 1.5;
  EXPECT_NEAR(mri::config::required_local_radius_m(c), 3.4, 1e-12);
  EXPECT_NO_THROW(mri::config::check_local_map_coverage(c));
  c.local_radius_m = 3.39;
  try {
    mri::config::check_local_map_coverage(c);
    ADD_FAILURE() << "3.39 m accepted for a 3.4 m need";
  } catch (const mri::config::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("mapping.local_radius_m = 3.39"), std::string::npos) << what;
    EXPECT_NE(what.find("planning.horizon_m = 3"), std::string::npos) << what;
    EXPECT_NE(what.find("3.4 m"), std::string::npos) << what;
  }
  c.local_rate_hz = 5;  // slower updates: the drone moves 0.3 m between them
  c.local_radius_m = 3.5;
  EXPECT_THROW(mri::config::check_local_map_coverage(c), mri::config::Error);
}

TEST(PipelineConfigs, ThePlannerAndTheSafetyLayerMustKnowTheSameVehicle) {
  mri::config::VehicleAgreement v;
  v.planning_robot_radius_m = v.admittance_robot_radius_m = 0.2;
  v.planning_margin_m = v.admittance_margin_m = 0.05;
  for (int i = 0; i < 3; ++i) {
    v.planning_geofence_min_m[i] = v.admittance_geofence_min_m[i] = i == 2 ? 0.0 : -20.0;
    v.planning_geofence_max_m[i] = v.admittance_geofence_max_m[i] = i == 2 ? 3.0 : 20.0;
  }
  v.planning_disc = v.admittance_fixed_altitude = true;
  v.planning_altitude_m = v.admittance_altitude_m = 0.8;
  EXPECT_NO_THROW(mri::config::check_vehicle_agreement(v));
  auto message = [](const mri::config::VehicleAgreement& x) {
    try {
      mri::config::check_vehicle_agreement(x);
    } catch (const mri::config::Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  auto w = v;
  w.planning_robot_radius_m = 0.15;
  EXPECT_NE(message(w).find("planning.robot_radius_m = 0.15 differs from admittance.safety.robot_radius_m = 0.2"), std::string::npos) << message(w);
  w = v;
  w.admittance_margin_m = 0.1;
  EXPECT_NE(message(w).find("admittance.safety.obstacle_margin_m = 0.1"), std::string::npos) << message(w);
  w = v;
  w.admittance_geofence_max_m[2] = 2.5;
  EXPECT_NE(message(w).find("planning.geofence_max_m (z) = 3 differs from admittance.safety.geofence_max_m (z) = 2.5"), std::string::npos)
      << message(w);
  w = v;
  w.admittance_altitude_m = 1.0;
  EXPECT_NE(message(w).find("planning.altitude_m = 0.8 differs from admittance.fixed_altitude.altitude_m = 1"), std::string::npos) << message(w);
  w.admittance_fixed_altitude = false;  // flying free in 3-D: the admittance's altitude is not used
  EXPECT_EQ(message(w), "accepted");
}

// The shipped files agree with each other, and a pipeline whose files do not is refused by name.
TEST(PipelineConfigs, TheShippedConfigsAgreeAndABrokenSetIsRefusedNamingItsFolder) {
  const std::string shipped = std::string(MRI_SOURCE_DIR) + "/config";
  EXPECT_NO_THROW(mri::tools::check_pipeline_configs(shipped));
  const std::string dir = ::testing::TempDir() + "pipeline_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/mapping.yaml") << "mapping:\n  local_radius_m: 3.0\n";
  std::ofstream(dir + "/planning.yaml") << "planning:\n  horizon_m: 3.0\n";
  try {
    mri::tools::check_pipeline_configs(dir);
    ADD_FAILURE() << "a 3.0 m map/local accepted for a 3.0 m horizon";
  } catch (const mri::config::Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + ": mapping.local_radius_m = 3 "), std::string::npos) << e.what();
  }
  std::ofstream(dir + "/planning.yaml") << "planning:\n  horizon_m: 2.5\n";  // 2.5 + 0.25 + 0.15 = 2.9 <= 3
  EXPECT_NO_THROW(mri::tools::check_pipeline_configs(dir));
  std::filesystem::remove_all(dir);
}

TEST(RunLimits, TheReportJudgesARunByTheConfigsItUsed) {
  // The shipped configs: 3 m/s^2, 100 Hz, and a hold at the latest 0.25 s (the gateway's marker
  // timeout) + 0.3 s (the admittance's force timeout) + 0.01 s (one control step) after a link drops.
  const mri::tools::RunLimits shipped = mri::tools::run_limits(std::string(MRI_SOURCE_DIR) + "/config");
  EXPECT_EQ(shipped.command_max_acceleration_m_s2, 3.0);
  EXPECT_NEAR(shipped.control_period_s, 0.01, 1e-12);
  EXPECT_NEAR(shipped.link_drop_hold_s, 0.56, 1e-12);
  EXPECT_EQ(shipped.map_save_period_s, 0.0);  // the shipped mapping keeps no map file
  // Each figure follows its key.
  const std::string dir = ::testing::TempDir() + "limits_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/admittance.yaml") << "admittance:\n  rate_hz: 50\n  force_timeout_s: 0.5\n";
  std::ofstream(dir + "/headset_gateway.yaml") << "headset_gateway:\n  marker_timeout_s: 0.1\n";
  const mri::tools::RunLimits own = mri::tools::run_limits(dir);
  EXPECT_NEAR(own.control_period_s, 0.02, 1e-12);
  EXPECT_NEAR(own.link_drop_hold_s, 0.1 + 0.5 + 0.02, 1e-12);
  std::ofstream(dir + "/mapping.yaml") << "mapping:\n  map_path: /tmp/x.mrimap\n  save_period_s: 2.0\n";
  EXPECT_EQ(mri::tools::run_limits(dir).map_save_period_s, 2.0);
  std::filesystem::remove_all(dir);
}

TEST(ProcSample, AProcessCostsWhatProcSaysAndAnEndedOneCannotBeRead) {
  // Burn a little CPU of our own, then read it back through /proc.
  volatile double x = 0;
  for (int i = 0; i < 20000000; ++i) x = x + 1e-9 * i;
  double cpu = -1, rss = -1;
  ASSERT_TRUE(mri::tools::sample_process(::getpid(), cpu, rss));
  EXPECT_GT(cpu, 0.0);
  EXPECT_GT(rss, 1.0);  // MiB: a gtest binary holds more than one
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  EXPECT_FALSE(mri::tools::sample_process(child, cpu, rss));
}

// A run plan from the shipped configs: every process of the launch file that reads a file of the
// config folder gets that file with the scenario's `services` and then --set on top; the gateway and
// the person share the run's port; a run with faults makes mapping save its map in the run's folder;
// with --autopilot px4 the bridge's launch file joins and the bridge asks for offboard; an override
// that names no process is refused with its name.
TEST(SimPlan, EveryServiceOfTheLaunchGetsItsFileWithTheScenarioThenTheCommandLineOnTop) {
  namespace fs = std::filesystem;
  const fs::path configs = fs::path(MRI_SOURCE_DIR) / "config";
  mri::tools::RunOptions o;
  o.configs = configs;
  o.scenario = configs / "scenarios" / "two_rooms.yaml";  // services: admittance fixed altitude, planning, mapping
  o.out = "/run/out";
  o.port = 4321;
  o.cli_overrides = YAML::Load("{planning: {seed: 9}, sim: {camera_rate_hz: 7}}");
  const mri::tools::RunPlan plan = mri::tools::plan_run(o);
  EXPECT_EQ(plan.services, (std::vector<std::string>{"mapping", "planning", "admittance", "headset_gateway"}));
  ASSERT_EQ(plan.launch_files.size(), 1u);
  auto file = [&](const std::string& name) {
    for (const auto& [n, content] : plan.config_files)
      if (n == name) return content;
    ADD_FAILURE() << "no " << name;
    return YAML::Node();
  };
  const YAML::Node planning = file("planning.yaml");
  EXPECT_EQ(planning["planning"]["seed"].as<int>(), 9);               // --set over the scenario's 3
  EXPECT_EQ(planning["planning"]["horizon_m"].as<double>(), 5.0);     // the scenario's
  EXPECT_TRUE(planning["planning"]["unknown_is_free"].IsDefined());  // the shipped file's own keys stay
  EXPECT_TRUE(planning["dds"].IsDefined());
  EXPECT_TRUE(file("admittance.yaml")["admittance"]["fixed_altitude"]["enabled"].as<bool>());
  EXPECT_EQ(file("mapping.yaml")["mapping"]["local_radius_m"].as<double>(), 5.5);
  EXPECT_EQ(file("mapping.yaml")["mapping"]["map_path"].as<std::string>(), "");  // no faults: no persistence
  EXPECT_EQ(file("headset_gateway.yaml")["headset_gateway"]["port"].as<int>(), 4321);
  EXPECT_EQ(file("person.yaml")["person"]["port"].as<int>(), 4321);
  EXPECT_EQ(file("sim.yaml")["sim"]["camera_rate_hz"].as<int>(), 7);
  EXPECT_EQ(file("sim.yaml")["sim"]["scenario"].as<std::string>(), o.scenario.string());
  EXPECT_EQ(file("recorder.yaml")["recorder"]["output"].as<std::string>(), "/run/out/recording.mcap");
  for (const auto& [n, content] : plan.config_files) EXPECT_NE(n, "px4_bridge.yaml");

  o.faults = true;
  o.autopilot = "px4";
  const mri::tools::RunPlan px4 = mri::tools::plan_run(o);
  ASSERT_EQ(px4.launch_files.size(), 2u);
  EXPECT_EQ(px4.services.back(), "px4_bridge");
  for (const auto& [n, content] : px4.config_files) {
    if (n == "px4_bridge.yaml") { EXPECT_TRUE(content["px4_bridge"]["request_offboard"].as<bool>()); }
    if (n == "sim.yaml") { EXPECT_EQ(content["sim"]["autopilot"].as<std::string>(), "px4"); }
    if (n == "mapping.yaml") {
      EXPECT_EQ(content["mapping"]["map_path"].as<std::string>(), "/run/out/map.mrimap");
      EXPECT_EQ(content["mapping"]["save_period_s"].as<double>(), 2.0);
    }
  }

  o.cli_overrides = YAML::Load("{mapng: {resolution_m: 0.1}}");
  try {
    mri::tools::plan_run(o);
    ADD_FAILURE() << "a misspelt service was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'mapng'"), std::string::npos) << e.what();
  }
}

// ------------------------------------------------------------------------------------ mri topic echo

#include "dds/raw.hpp"
#include "dds/types.hpp"
#include "type_registry.hpp"

TEST(TypeRegistry, EveryPipelineTopicsTypeCanBeEchoedAndTheMeshMarkerReads) {
  for (const mri::dds::TopicRow& t : mri::dds::pipeline_topics()) EXPECT_NE(mri::tools::find_type(t.dds_type), nullptr) << t.name;
  const mri::tools::TypeEntry* e = mri::tools::find_type("visualization_msgs::msg::dds_::Marker_");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->ros_name, "visualization_msgs/msg/Marker");
  visualization_msgs::msg::Marker m;
  m.type(visualization_msgs::msg::Marker_Constants::TRIANGLE_LIST);
  m.points().resize(2);
  m.points()[1].x(1.5);
  const std::string yaml = e->to_yaml(&m, 16);
  EXPECT_NE(yaml.find("type: 11"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("x: 1.5"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("mesh_use_embedded_materials: false"), std::string::npos) << yaml;
}
