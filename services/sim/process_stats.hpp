// What a run measured per process (the launcher writes it, the report reads it), and its JSON form in
// report.json, from which `mri sim --report DIR` reads it back.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace mri::sim {

// A stretch without the process: from its death (or a fault sent to it) to READY=1 of the next run;
// up_ns 0 when it never came back. Wall-clock nanoseconds (the pipeline's shared clock).
struct Outage {
  long long down_ns = 0, up_ns = 0;
  bool fault = false;  // a FaultSpec killed it
};

// CPU time from /proc (user + system, every thread), resident memory, restarts.
struct ProcessStats {
  std::string name;
  std::vector<Outage> outages;
  std::vector<std::pair<double, double>> rss_mib;  // resident memory every 5 s: (s since the launch, MiB)
  unsigned restarts = 0;
  double cpu_s = 0;
  double wall_s = 0;  // time it was running
  double max_rss_mib = 0;
  int last_status = 0;  // exit status, or 128 + signal
  double cpu_percent() const { return wall_s > 0 ? 100.0 * cpu_s / wall_s : 0.0; }  // of one core
};

nlohmann::json to_json(const std::vector<ProcessStats>& processes);
// Throws std::runtime_error naming the entry and field that is missing or of the wrong type.
std::vector<ProcessStats> process_stats_from_json(const nlohmann::json& j);

}  // namespace mri::sim
