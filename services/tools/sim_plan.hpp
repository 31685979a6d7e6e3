// What a simulation run is, before anything starts: which launch files it runs and the config file
// of every process, from the scenario, the service configs and the command line. Pure: it reads the
// config folder and the scenario and returns what mri sim writes; nothing is started or written.
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace mri::tools {

struct RunOptions {
  std::filesystem::path configs;   // the config folder: <service>.yaml, launch/, scenarios/
  std::filesystem::path scenario;  // the scenario file, absolute
  std::filesystem::path out;       // the run's output folder, absolute
  YAML::Node cli_overrides;        // --set, as {service: {key: value}}, over the scenario's `services`
  int port = 9090;                 // the headset gateway's (and so the person's) port
  std::string bind_address;        // empty: the gateway's own
  std::string web_root;            // the headset page's folder; empty: none
  std::string autopilot = "mri";   // mri | px4 (the PX4 bridge's launch file joins)
  int repeat = 0;                  // > 0: the person's script runs this many times
  bool faults = false;             // the scenario kills processes: mapping saves its map for them
};

struct RunPlan {
  std::vector<std::filesystem::path> launch_files;               // run together, in this order
  std::vector<std::pair<std::string, YAML::Node>> config_files;  // file name in <out>/config, content
  std::vector<std::string> services;                             // the processes configured from <configs>/<name>.yaml
};

// b's keys over a's, maps merged key by key.
YAML::Node merge_yaml(const YAML::Node& a, const YAML::Node& b);

// Throws std::invalid_argument naming the bad entry when an override names no process of the run's
// configs (a misspelt service in a scenario's `services` or in --set).
RunPlan plan_run(const RunOptions& options);

}  // namespace mri::tools
