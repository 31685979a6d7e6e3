#include "sim_plan.hpp"

#include <set>
#include <stdexcept>

#include "launcher.hpp"

namespace mri::tools {

namespace fs = std::filesystem;

YAML::Node merge_yaml(const YAML::Node& a, const YAML::Node& b) {
  if (!b.IsDefined() || b.IsNull()) return YAML::Clone(a);
  if (!a.IsMap() || !b.IsMap()) return YAML::Clone(b);
  YAML::Node out = YAML::Clone(a);
  for (const auto& kv : b) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node existing = out[key];
    out[key] = merge_yaml(existing, kv.second);
  }
  return out;
}

namespace {

constexpr const char* kConfigArg = "${MRI_SIM_DIR}/config/";

// The service configs a launch names: `--config ${MRI_SIM_DIR}/config/<name>.yaml` for a <name>.yaml
// that the config folder holds. The simulation's own processes (sim, person, recorder) have no file
// there: their configs are the run's.
std::vector<std::string> launch_services(const LaunchSpec& launch, const fs::path& configs) {
  std::vector<std::string> out;
  for (const ProcessSpec& p : launch.processes)
    for (const std::string& a : p.command) {
      if (a.rfind(kConfigArg, 0) != 0) continue;
      const fs::path file = a.substr(std::char_traits<char>::length(kConfigArg));
      if (file.extension() == ".yaml" && fs::exists(configs / file)) out.push_back(file.stem().string());
    }
  return out;
}

}  // namespace

RunPlan plan_run(const RunOptions& o) {
  RunPlan plan;
  plan.launch_files.push_back(o.configs / "launch" / "sim.yaml");
  if (o.autopilot == "px4") plan.launch_files.push_back(o.configs / "launch" / "px4_bridge.yaml");
  for (const fs::path& f : plan.launch_files)
    for (const std::string& s : launch_services(load_launch_file(f.string(), false), o.configs)) plan.services.push_back(s);

  const YAML::Node scenario = YAML::LoadFile(o.scenario.string());
  const YAML::Node from_scenario = scenario["services"] ? scenario["services"] : YAML::Node(YAML::NodeType::Map);
  const YAML::Node overrides = merge_yaml(from_scenario, o.cli_overrides);
  // Every override names a service config of the folder (run in this mode or another) or the drone.
  std::set<std::string> known{"sim"};
  for (const auto& e : fs::directory_iterator(o.configs))
    if (e.is_regular_file() && e.path().extension() == ".yaml") known.insert(e.path().stem().string());
  if (overrides && overrides.IsMap())
    for (const auto& kv : overrides) {
      const std::string name = kv.first.as<std::string>();
      if (known.count(name)) continue;
      std::string names;
      for (const std::string& k : known) names += (names.empty() ? "" : ", ") + k;
      throw std::invalid_argument("services: '" + name + "' is no process of the run (" + names + ")");
    }

  for (const std::string& svc : plan.services) {
    YAML::Node base = YAML::LoadFile((o.configs / (svc + ".yaml")).string());
    YAML::Node own = merge_yaml(base[svc], overrides ? overrides[svc] : YAML::Node());
    if (svc == "headset_gateway") {
      own["port"] = o.port;
      if (!o.bind_address.empty()) own["bind_address"] = o.bind_address;
      if (!o.web_root.empty()) own["web_root"] = o.web_root;
    }
    if (svc == "mapping" && o.faults && (!own["map_path"] || own["map_path"].as<std::string>().empty())) {
      // A run with faults: mapping saves its map often, so a killed mapping comes back with it.
      own["map_path"] = (o.out / "map.mrimap").string();
      // Every 2 s unless the scenario or --set chose (config/mapping.yaml's own period is for the board).
      const bool chosen = overrides && overrides[svc] && overrides[svc]["save_period_s"];
      if (!chosen) own["save_period_s"] = 2.0;
    }
    if (svc == "px4_bridge") own["request_offboard"] = true;  // the simulated pilot hands over as soon as setpoints stream
    base[svc] = own;
    plan.config_files.emplace_back(svc + ".yaml", base);
  }
  YAML::Node sim;
  sim["sim"] = merge_yaml(YAML::Node(YAML::NodeType::Map), overrides ? overrides["sim"] : YAML::Node());
  sim["sim"]["scenario"] = o.scenario.string();
  sim["sim"]["setpoint_trace"] = (o.out / "setpoint_trace.csv").string();
  if (o.autopilot == "px4") sim["sim"]["autopilot"] = "px4";
  plan.config_files.emplace_back("sim.yaml", sim);
  YAML::Node person;
  person["person"]["scenario"] = o.scenario.string();
  person["person"]["port"] = o.port;
  if (o.repeat > 0) person["person"]["repeat"] = o.repeat;
  plan.config_files.emplace_back("person.yaml", person);
  YAML::Node recorder;
  recorder["recorder"]["output"] = (o.out / "recording.mcap").string();
  plan.config_files.emplace_back("recorder.yaml", recorder);
  return plan;
}

}  // namespace mri::tools
