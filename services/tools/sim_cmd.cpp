#include "sim_cmd.hpp"

#include "config_check.hpp"

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "launcher.hpp"
#include "person_script.hpp"
#include "report.hpp"
#include "recording_mcap.hpp"
#include "sim_plan.hpp"

#ifndef MRI_SOURCE_DIR
#define MRI_SOURCE_DIR "."
#endif

namespace mri::tools {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

// The limits the report judges the run by, from the configs the run used.
void apply_run_limits(sim::ReportSpec& spec, const std::string& config_dir) {
  const RunLimits l = run_limits(config_dir);
  spec.command_max_acceleration_m_s2 = l.command_max_acceleration_m_s2;
  spec.control_period_s = l.control_period_s;
  spec.link_drop_hold_s = l.link_drop_hold_s;
  spec.map_save_period_s = l.map_save_period_s;
  spec.vehicle_lag_s = l.vehicle_lag_s;
}

void usage() {
  std::cout << "usage: mri sim [scenario] [--out DIR] [--port N] [--time-limit S] [--autopilot mri|px4]\n"
               "  scenario        a name in the scenarios folder (default: default) or a path to a .yaml\n"
               "  --out DIR       where the report goes (default: sim-out/<scenario>-<time>)\n"
               "  --port N        the gateway's WebSocket and web page (default 9090; 0 picks a free port)\n"
               "  --time-limit S  stop the run after S seconds (default: the scenario's time_limit_s)\n"
               "  --report DIR    only write the report again from DIR's recording (after a change to the report)\n"
               "  --prepare       only write the run's configs into --out (for deploy/docker-compose.yml)\n"
               "  --bind ADDR     the gateway's address (default 127.0.0.1; 0.0.0.0 in a container)\n"
               "  --set S.K=V     override a service's config key for this run (sim.camera_rate_hz=30,\n"
               "                  admittance.safety.max_speed_m_s=1.0), on top of the scenario's `services`\n"
               "  --repeat N      the person's script runs N times (a soak: soak --repeat 50 is about 30 min);\n"
               "                  the time limit grows with it\n"
               "  --autopilot px4 the simulated drone stands in for PX4 (its fmu/ topics, NED) and the PX4 bridge\n"
               "                  flies it, asking for offboard as a pilot would switch to it (default: mri)\n"
               "Every service runs as its own process; open http://127.0.0.1:PORT/ to watch the run live.\n"
               "The exit status is 0 when the scenario's pass criteria hold, 1 when they do not.\n";
}

std::string config_dir() {
  if (const char* v = std::getenv("MRI_CONFIG_DIR"); v && *v) return v;
  return std::string(MRI_SOURCE_DIR) + "/config";
}
std::string web_dir() {
  if (const char* v = std::getenv("MRI_WEB_DIR"); v && *v) return v;
  return std::string(MRI_SOURCE_DIR) + "/services/headset_gateway/web";
}

int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  int port = 0;
  if (fd >= 0 && ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 && ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0)
    port = ntohs(a.sin_port);
  if (fd >= 0) ::close(fd);
  return port;
}

void write_yaml(const fs::path& path, const YAML::Node& node) {
  std::ofstream out(path);
  out << "# Written by mri sim for this run.\n" << YAML::Dump(node) << "\n";
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::string timestamp() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

// Metrics, report.json, report.html and figures/ from <out>/recording.mcap.
int write_report(const fs::path& out, const sim::ReportSpec& spec, const std::vector<sim::ProcessStats>& processes, const std::vector<sim::Check>& run_checks,
                 double wall_s) {
  sim::Recording rec;
  try {
    const fs::path file = out / "recording.mcap";
    if (!fs::exists(file)) throw std::runtime_error("the recorder wrote no " + file.string() + " (see sim.log)");
    sim::RecordingReadStats read;
    rec = sim::recording_from_mcap(file.string(), spec.pose_rate_hz, &read);
    if (read.truncated) std::cerr << "mri sim: " << file.string() << " ends before its summary (the recorder was killed); read what it holds\n";
    if (read.undecodable > 0) std::cerr << "mri sim: " << read.undecodable << " messages in " << file.string() << " did not decode\n";
    const fs::path trace = out / "setpoint_trace.csv";
    if (fs::exists(trace))
      if (const std::size_t bad = sim::join_setpoint_trace(rec, trace.string()))
        std::cerr << "mri sim: " << bad << " unreadable lines in " << trace.string() << " skipped\n";
  } catch (const std::exception& e) {
    std::cerr << "mri sim: " << e.what() << "\n";
    return 1;
  }
  sim::Metrics metrics = sim::compute_metrics(rec, spec, processes);
  for (const auto& c : run_checks) {  // how the run went comes first
    metrics.checks.insert(metrics.checks.begin(), c);
    metrics.pass = metrics.pass && c.pass;
  }

  Json report = sim::report_json(spec, metrics, processes);
  report["wall_s"] = wall_s;
  // How the run went, apart from the recording: `--report` takes these over as they are.
  report["run_checks"] = Json::array();
  for (const sim::Check& c : run_checks)
    report["run_checks"].push_back({{"name", c.name}, {"value", c.value}, {"limit", c.limit}, {"pass", c.pass}, {"text", c.text}});
  report["output"] = out.string();
  {
    std::ofstream j(out / "report.json");
    j << report.dump(2) << "\n";
    std::ofstream h(out / "report.html");
    h << sim::report_html(rec, spec, metrics, processes);
    // The plots also as files, for papers and READMEs.
    const sim::ReportFigures f = sim::report_figures(rec, spec, metrics);
    fs::create_directories(out / "figures");
    for (const auto& [name, svg] : {std::pair<const char*, const std::string*>{"fig4_forces.svg", &f.forces}, {"fig4_positions.svg", &f.positions},
                                    {"fig4_damping.svg", &f.damping}, {"fig5_xy.svg", &f.xy}})
      if (!svg->empty()) std::ofstream(out / "figures" / name) << *svg;
  }

  std::cout << "\nmri sim: " << spec.name << (metrics.pass ? " PASSED" : " FAILED") << " in " << static_cast<int>(wall_s) << " s\n";
  for (const auto& c : metrics.checks) std::cout << "  [" << (c.pass ? "pass" : "FAIL") << "] " << c.name << ": " << c.text << "\n";
  auto opt = [](const std::optional<double>& v, int digits) {
    if (!v) return std::string("-");
    std::ostringstream o;
    o.setf(std::ios::fixed);
    o.precision(digits);
    o << *v;
    return o.str();
  };
  std::cout << "  RMSE p_r - p_c: FPVI " << opt(metrics.rmse_fpvi_m, 4) << " m, APVI " << opt(metrics.rmse_apvi_m, 4)
            << " m (paper 0.0373 / 2.0142)\n"
            << "  minimum clearance " << opt(metrics.min_clearance_m, 3) << " m, collisions " << metrics.collisions << "\n"
            << "  report   " << (out / "report.html").string() << "\n           " << (out / "report.json").string() << "\n";
  return metrics.pass ? 0 : 1;
}

}  // namespace

int sim_command(int argc, char** argv) {
  std::string scenario_arg = "default", out_arg, report_dir, bind_address, autopilot = "mri";
  int repeat = 0;
  YAML::Node cli_overrides(YAML::NodeType::Map);  // --set service.key=value
  bool prepare_only = false;
  int port = 9090;
  double time_limit_s = -1;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* what) -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(std::string(what) + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "-h" || a == "--help") {
        usage();
        return 0;
      } else if (a == "--out") out_arg = value("--out");
      else if (a == "--port") port = std::stoi(value("--port"));
      else if (a == "--time-limit") time_limit_s = std::stod(value("--time-limit"));
      else if (a == "--report") report_dir = value("--report");
      else if (a == "--prepare") prepare_only = true;
      else if (a == "--bind") bind_address = value("--bind");
      else if (a == "--set") {
        const std::string kv = value("--set");
        const auto eq = kv.find('=');
        if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--set takes service.key=value, got '" + kv + "'");
        std::vector<std::string> path;
        std::stringstream keys(kv.substr(0, eq));
        for (std::string k; std::getline(keys, k, '.');) path.push_back(k);
        if (path.size() < 2) throw std::invalid_argument("--set takes service.key=value, got '" + kv + "'");
        YAML::Node leaf = YAML::Load(kv.substr(eq + 1));
        for (auto it = path.rbegin(); it != path.rend(); ++it) {
          YAML::Node up(YAML::NodeType::Map);
          up[*it] = leaf;
          leaf = up;
        }
        cli_overrides = merge_yaml(cli_overrides, leaf);
      } else if (a == "--repeat") {
        repeat = std::stoi(value("--repeat"));
        if (repeat < 1) throw std::invalid_argument("--repeat must be 1 or more");
      } else if (a == "--autopilot") {
        autopilot = value("--autopilot");
        if (autopilot != "mri" && autopilot != "px4") throw std::invalid_argument("--autopilot must be mri or px4, got '" + autopilot + "'");
      }
      else if (!a.empty() && a[0] == '-') throw std::invalid_argument("unknown option " + a);
      else scenario_arg = a;
    } catch (const std::exception& e) {
      std::cerr << "mri sim: " << e.what() << "\n";
      usage();
      return 64;
    }
  }
  if (!report_dir.empty()) {
    // The run's own scenario file and what the run recorded about its processes.
    const fs::path dir = fs::absolute(report_dir);
    try {
      const YAML::Node sim_config = YAML::LoadFile((dir / "config" / "sim.yaml").string());
      const std::string scenario = sim_config["sim"]["scenario"].as<std::string>();
      sim::ReportSpec spec = sim::load_report_spec(config::Node::load_file(scenario));
      if (spec.name.empty()) spec.name = fs::path(scenario).stem().string();
      apply_run_limits(spec, (dir / "config").string());
      std::vector<sim::ProcessStats> processes;
      std::vector<sim::Check> run_checks;
      double wall_s = 0;
      if (std::ifstream old(dir / "report.json"); old) {
        const Json previous = Json::parse(old);
        processes = sim::process_stats_from_json(previous.at("processes"));
        wall_s = previous.value("wall_s", 0.0);
        for (const auto& c : previous.value("run_checks", Json::array()))
          run_checks.push_back({c.at("name").get<std::string>(), c.at("value").get<double>(), c.at("limit").get<double>(), c.at("pass").get<bool>(),
                                c.at("text").get<std::string>()});
      }
      return write_report(dir, spec, processes, run_checks, wall_s);
    } catch (const std::exception& e) {
      std::cerr << "mri sim --report: " << e.what() << "\n";
      return 1;
    }
  }
  if (port < 0 || port > 65535) {
    std::cerr << "mri sim: --port must be 0..65535\n";
    return 64;
  }

  const fs::path configs = config_dir();
  fs::path scenario = scenario_arg;
  if (scenario.extension() != ".yaml" && scenario_arg.find('/') == std::string::npos)
    scenario = configs / "scenarios" / (scenario_arg + ".yaml");
  if (!fs::exists(scenario)) {
    std::cerr << "mri sim: no scenario " << scenario << " (the scenarios are in " << (configs / "scenarios") << ")\n";
    return 64;
  }
  scenario = fs::absolute(scenario);

  // The scenario is checked before anything starts.
  sim::ReportSpec spec;
  YAML::Node scenario_yaml;
  std::vector<FaultSpec> faults;
  try {
    config::Node root = config::Node::load_file(scenario.string());
    spec = sim::load_report_spec(root);
    sim::load_script(root.child("person"));  // the person checks the rest of its section when it starts
    const bool scenario_time_limit = time_limit_s < 0;
    if (scenario_time_limit) {
      time_limit_s = 300;
      root.read("time_limit_s", time_limit_s, 1.0, 86400.0);
    }
    scenario_yaml = YAML::LoadFile(scenario.string());
    if (repeat > 0 && scenario_time_limit) {  // the scenario's limit is for its own number of runs
      const int own = scenario_yaml["person"] && scenario_yaml["person"]["repeat"] ? scenario_yaml["person"]["repeat"].as<int>() : 1;
      time_limit_s *= static_cast<double>(repeat) / std::max(1, own);
    }
    // Checked against the launch's processes below.
    for (config::Node f : root.children("faults")) faults.push_back(parse_fault(f));
  } catch (const std::exception& e) {
    std::cerr << "mri sim: " << e.what() << "\n";
    return config::kExitConfig;
  }
  if (spec.name.empty()) spec.name = scenario.stem().string();

  RunPlan plan;
  const fs::path out = fs::absolute(out_arg.empty() ? fs::path("sim-out") / (spec.name + "-" + timestamp()) : fs::path(out_arg));
  try {
    fs::create_directories(out / "config");
    fs::remove(out / "recording.mcap");
    fs::remove(out / "report.json");
    fs::remove(out / "sim.log");
    if (port == 0) port = free_port();

    // Each service's config: its file in the config folder with the scenario's `services` and then
    // --set on top; the simulation's own processes' configs (sim_plan.hpp).
    RunOptions options;
    options.configs = configs;
    options.scenario = scenario;
    options.out = out;
    options.cli_overrides = cli_overrides;
    options.port = port;
    options.bind_address = bind_address;
    if (fs::exists(fs::path(web_dir()) / "index.html")) options.web_root = web_dir();
    options.autopilot = autopilot;
    options.repeat = repeat;
    options.faults = !faults.empty();
    plan = plan_run(options);
    if (options.faults) fs::remove(out / "map.mrimap");
    for (const auto& [name, content] : plan.config_files) write_yaml(out / "config" / name, content);
    check_pipeline_configs((out / "config").string());  // the rules between the services' configs
    apply_run_limits(spec, (out / "config").string());
  } catch (const config::Error& e) {
    std::cerr << "mri sim: " << e.what() << "\n";
    return config::kExitConfig;
  } catch (const std::invalid_argument& e) {  // an override that names no process
    std::cerr << "mri sim: " << scenario.string() << ": " << e.what() << "\n";
    return config::kExitConfig;
  } catch (const std::exception& e) {
    std::cerr << "mri sim: " << e.what() << "\n";
    return 1;
  }

  if (prepare_only) {
    std::cout << "mri sim: the configs of a " << spec.name << " run are in " << (out / "config").string() << "\n"
              << "  MRI_SIM_DIR=" << out.string() << " MRI_SOURCE_DIR=" << MRI_SOURCE_DIR
              << " docker-compose -f deploy/docker-compose.yml up --abort-on-container-exit\n"
              << "  mri sim --report " << out.string() << "\n";
    return 0;
  }
  ::setenv("MRI_SIM_DIR", out.c_str(), 1);
  tools::LaunchSpec launch;
  try {
    for (const fs::path& f : plan.launch_files) {  // with px4, the bridge joins the processes
      const LaunchSpec part = load_launch_file(f.string());
      if (launch.processes.empty()) launch = part;
      else launch.processes.insert(launch.processes.end(), part.processes.begin(), part.processes.end());
    }
  } catch (const config::Error& e) {
    std::cerr << "mri sim: " << e.what() << "\n";
    return config::kExitConfig;
  }
  launch.log_path = (out / "sim.log").string();
  for (const auto& f : faults) {
    const bool known = std::any_of(launch.processes.begin(), launch.processes.end(), [&](const ProcessSpec& p) { return p.name == f.process; });
    if (!known) {
      std::cerr << "mri sim: " << scenario.string() << ": faults: '" << f.process << "' is not one of the run's processes\n";
      return config::kExitConfig;
    }
  }
  launch.faults = faults;

  std::cout << "mri sim: scenario " << spec.name << " (" << scenario.string() << ")"
            << (autopilot == "px4" ? ", the drone as PX4 behind the PX4 bridge" : "") << "\n"
            << "  output   " << out.string() << " (every process's log in sim.log)\n"
            << "  watch    http://127.0.0.1:" << port << "/\n"
            << "  limit    " << time_limit_s << " s\n"
            << std::flush;

  // The time limit: the run is stopped and then fails its check.
  std::atomic<bool> stop{false}, timed_out{false};
  std::mutex m;
  std::condition_variable cv;
  bool over = false;
  // Signals stay with the launcher: this thread must not take SIGCHLD, SIGINT or SIGTERM from it.
  sigset_t signals, old_signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGCHLD);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, &old_signals);
  std::thread limit([&] {
    std::unique_lock<std::mutex> lock(m);
    if (!cv.wait_for(lock, std::chrono::duration<double>(time_limit_s), [&] { return over; })) {
      timed_out.store(true);
      stop.store(true);
    }
  });
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<ProcessStats> stats;
  const int launch_rc = run_launch(launch, true, &stop, &stats);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  {
    std::lock_guard<std::mutex> lock(m);
    over = true;
  }
  cv.notify_all();
  limit.join();
  pthread_sigmask(SIG_SETMASK, &old_signals, nullptr);

  int person_status = -1;
  for (const auto& p : stats)
    if (p.name == "person") person_status = p.last_status;

  std::vector<sim::Check> run_checks;
  auto run_check = [&](const std::string& name, bool pass, const std::string& text) {
    run_checks.push_back(sim::Check{name, pass ? 1.0 : 0.0, 1.0, pass, text});
  };
  if (launch_rc != 0 && !timed_out.load()) run_check("every process ran", false, "a required process failed (see sim.log)");
  // A person stopped at the time limit exits 0 as every service stopped by a signal does: that is
  // not a script that ran to its end.
  run_check("the person's script ran to its end", person_status == 0 && !timed_out.load(),
            timed_out.load() ? "stopped at the time limit before its end"
            : person_status == 0 ? "exit status 0"
                                 : "exit status " + std::to_string(person_status) + " (see sim.log)");
  run_check("finished in time", !timed_out.load(),
            timed_out.load() ? "stopped at the " + std::to_string(static_cast<int>(time_limit_s)) + " s limit" : "in " + std::to_string(static_cast<int>(wall_s)) + " s");
  return write_report(out, spec, stats, run_checks, wall_s);
}

}  // namespace mri::tools
