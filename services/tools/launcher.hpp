// `mri launch`: starts processes from a launch file, prefixes their output with their name, restarts
// them by policy, watches their systemd-style notifications (READY, WATCHDOG), forwards SIGINT/SIGTERM
// and waits for them, and fails when a required process fails.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "process_stats.hpp"

namespace mri::tools {

enum class RestartPolicy { never, on_failure, always };

struct ProcessSpec {
  std::string name;
  std::vector<std::string> command;  // argv; argv[0] is looked up beside `mri` first, then in PATH
  std::vector<std::string> env;      // "KEY=value" added to the environment
  RestartPolicy restart = RestartPolicy::never;
  double restart_delay_s = 0.5;
  unsigned max_restarts = 5;  // restarts allowed over the run
  bool required = false;      // its failure (or its end) stops the whole launch
  double watchdog_s = 0;      // > 0: kill and treat as failed when no WATCHDOG=1 for this long after READY=1
  bool console = true;        // its output goes to the terminal (always to the log file, when there is one)
  int nice = 0;               // scheduling niceness, as a unit's Nice= (below 0 needs CAP_SYS_NICE)
  std::vector<std::string> publish;  // TCP ports a container of it publishes (compose only)
};

// A fault to inject: at at_s after the launch started, send `signal` to the named process (for
// testing that the rest of the system rides it out).
struct FaultSpec {
  double at_s = 0;
  std::string process;
  int signal = 9;  // SIGKILL
};

struct LaunchSpec {
  std::vector<ProcessSpec> processes;
  std::vector<FaultSpec> faults;
  double stop_timeout_s = 5;  // after SIGTERM, SIGKILL what is still running
  std::string origin;
  std::string log_path;  // non-empty: every line (with its prefix) is also appended here
};

// What a run measured per process: the report's record of it.
using sim::Outage;
using sim::ProcessStats;

// Reads a launch file; ${VAR} and ${VAR:-default} are expanded from the environment in commands and env.
// expand = false keeps ${VAR} as written (for generating a compose file that substitutes them itself).
LaunchSpec load_launch_file(const std::string& path, bool expand = true);
LaunchSpec parse_launch(config::Node root, bool expand = true);
// The docker-compose file for a launch file read with expand = false: one service per process with
// the same command, restart policy and environment, plus a Fast DDS discovery server.
std::string compose_file(const LaunchSpec& spec, const std::string& launch_path);
std::string expand_variables(const std::string& text);
// One entry of a `faults` list (at_s, kill, signal), in a launch file or a scenario.
FaultSpec parse_fault(config::Node node);

// Runs until every process has ended, a required one fails, or `stop` becomes true (or SIGINT/SIGTERM
// arrives when handle_signals). Returns 0 on a clean end, 1 when a required process failed.
// stats, when given, receives one entry per process.
int run_launch(const LaunchSpec& spec, bool handle_signals = true, const std::atomic<bool>* stop = nullptr,
               std::vector<ProcessStats>* stats = nullptr);

int launch_command(int argc, char** argv);  // argv[0] is the launch file

// Removes the Fast DDS shared-memory files in dir that no live process maps (what killed processes
// leave behind); returns how many. The launcher runs it before starting, after every death by a
// signal and when everything has ended (a killed writer's data-sharing segment stays mapped by its
// readers until they end); `mri shm clean` runs it by hand.
int clean_stale_shm(const std::string& dir = "/dev/shm");

}  // namespace mri::tools
