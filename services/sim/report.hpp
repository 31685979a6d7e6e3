// The simulation report: the paper's metrics computed from a recording and the scenario's true world,
// the scenario's pass criteria checked against them, and report.json / report.html (with SVG plots
// like the paper's Fig. 4 and 5). No DDS; everything comes in as arguments.
//
// A scenario's `report` and `pass` sections:
//
//   report:
//     clearance_radius_m: 0.2       # the drone's body radius: clearance = distance to surfaces - this
//     surface_tolerance_m: 0        # a voxel is right when its centre is this close to a surface; 0: one voxel
//     goal_tolerance_m: 0.3         # goal_reached: the true pose this close to the goal when the planner says so
//     regions: [{name: person_room, min_m: [x, y, z], max_m: [x, y, z]}]   # where recall is measured
//   pass:
//     no_collision: true
//     goal_reached: true
//     max_fpvi_rmse_m: 0.1          # RMSE of p_r - p_c while in FPVI
//     min_bypass_deviation_m: 0.5   # the drone left the first APVI path by at least this
//     min_clearance_m: 0.05
//     planner_resumed: true         # it paused while the person took the drone around, then planned again
//     min_recall: [{map: merged, region: person_room, at_least: 0.5}]   # map: robot | device | merged
//     min_fusion_gain: [{region: person_room, at_least: 0.1}]   # merged recall above the better source's
//     paths_around: [{name: table, at_least_m: 0.25}]   # every path to the goal keeps this from the named
//                                                       # object, which the straight line to the goal hits
//     no_restarts: true
//     vehicle_within_lag: true      # the true pose trailed the command by at most the run's
//                                   # admittance.safety.vehicle_lag_s (p95 of 2 s windows; on
//                                   # unless set false)
//     max_recovery_s: 2.0           # every process killed by a fault was ready again this fast
//     max_hover_drift_m: 0.15       # while admittance was down, the drone moved at most this
//     min_map_recovered: 0.95       # a restarted mapping came back with this share of its voxels
//     max_work_resumed_s: 3.0       # each killed process did its work again this soon after it was
//                                   # ready: admittance flew (control/state out of HOLD), mapping
//                                   # published a map, the gateway had the headset connected again
//     link_drop_holds: true         # when the headset's link dropped, F_usr was zero and the drone held
//     max_resume_step_m: 0.05       # ... and p_c moved at most this per control step after it came back
//     link_drop_smooth: true        # ... and p_c's acceleration, from the drop until 1 s after the hold
//                                   # ended, stayed within the run's admittance.safety.max_acceleration_m_s2
//     max_memory_growth: 0.10       # no process's resident memory grew more than this after warm-up
//                                   # (the recorder among them: it writes as it goes)
//     memory_warmup_s: 60           # ... counted from here
//     no_control_loss: true         # control/setpoint (reliable) lost no sample
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "process_stats.hpp"
#include "recording.hpp"
#include "world.hpp"

namespace mri::sim {

struct Region {
  std::string name;
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
  bool contains(const Eigen::Vector3d& p) const { return (p.array() >= min.array()).all() && (p.array() <= max.array()).all(); }
};

struct RecallRequirement {
  std::string map;  // robot | device | merged
  std::string region;
  double at_least = 0;
};

struct PassCriteria {
  bool no_collision = true;
  bool goal_reached = false;
  std::optional<double> max_fpvi_rmse_m;
  std::optional<double> min_bypass_deviation_m;
  std::optional<double> min_clearance_m;
  bool planner_resumed = false;  // the planner paused for a bypass and took up planning again
  std::vector<RecallRequirement> min_recall;
  struct FusionGain {
    std::string region;
    double at_least = 0;
  };
  std::vector<FusionGain> min_fusion_gain;
  struct PathsAround {
    std::string name;
    double at_least_m = 0;
  };
  std::vector<PathsAround> paths_around;
  bool no_restarts = true;
  // The true pose trailed the command by at most the safety filter's vehicle_lag_s, at the 95th
  // percentile of the windows that tell (response_delays): the premise (M1) of the filter's
  // stopping curves, measured on the simulated vehicle. Judged when at least 5 windows tell.
  bool vehicle_within_lag = true;
  std::optional<double> max_recovery_s, max_hover_drift_m, min_map_recovered, max_work_resumed_s;
  bool link_drop_holds = false;
  std::optional<double> max_resume_step_m;
  bool link_drop_smooth = false;
  std::optional<double> max_memory_growth;
  double memory_warmup_s = 60;
  bool no_control_loss = false;
};

struct ReportSpec {
  std::string name, description;
  World world;
  double clearance_radius_m = 0.2;
  double surface_tolerance_m = 0;
  double goal_tolerance_m = 0.3;
  // The odometry and the true pose are read from the recording at most this often (Hz): the plots and
  // metrics need no more.
  double pose_rate_hz = 50;
  // The run's admittance.safety.max_acceleration_m_s2 (m/s^2), set by mri sim from the admittance
  // config it wrote; 0: unknown.
  double command_max_acceleration_m_s2 = 0;
  double control_period_s = 0.01;  // the admittance's step (1 / admittance.rate_hz), set by mri sim
  // After a headset's link drops, the drone holds by this time at the latest (s; set by mri sim from
  // the gateway's marker timeout and the admittance's force timeout and period).
  double link_drop_hold_s = 0.56;
  // How often the mapping service saves its map (s; mapping.save_period_s of the run, set by mri sim):
  // a killed mapping comes back with a map at most this old, so what it had this long before it was
  // killed is what it must come back with. 0: the map just before the kill.
  double map_save_period_s = 0;
  // The lag the safety filter assumes the vehicle follows its command within
  // (admittance.safety.vehicle_lag_s of the run, set by mri sim); 0: unknown.
  double vehicle_lag_s = 0;
  std::vector<Region> regions;
  PassCriteria pass;
};

// Reads name, description, world, report and pass from a scenario's root; throws config::Error.
ReportSpec load_report_spec(config::Node scenario);

struct Percentiles {
  std::size_t count = 0;
  double p50 = 0, p95 = 0, p99 = 0, max = 0;
};
Percentiles percentiles(std::vector<double> values);

// The vehicle's response to its commands, as a distribution: in windows of window_s, one every
// step_s, the delay d that best lines up the true position with the commanded one (the least mean
// squared distance between p(t) and c(t - d), d from 0 to max_delay_s in resolution_s). A vehicle
// that follows its command's velocity with a first-order lag of time constant T trails a steady
// motion by T, which is the lag (vehicle_lag_s) the safety filter's stopping curves assume. Windows
// in which the command moved less than min_motion_m tell nothing and are left out; so are those in
// which even the best delay leaves the two more than max_rms_m apart (a delay does not describe
// them: a sharp turn, which a lag cuts, a contact, a gust), which are counted.
struct ResponseParams {
  double window_s = 2.0, step_s = 0.5;
  double max_delay_s = 1.0, resolution_s = 0.01;
  double min_motion_m = 0.2, max_rms_m = 0.1;
};
struct ResponseDelays {
  std::vector<double> delay_s;   // one per window that tells
  std::vector<double> window_s;  // each such window's start
  std::size_t not_following = 0;  // windows that moved enough but no delay described
};
ResponseDelays response_delays(const std::vector<double>& command_t, const std::vector<Eigen::Vector3d>& command,
                               const std::vector<double>& truth_t, const std::vector<Eigen::Vector3d>& truth,
                               const ResponseParams& params = {});

struct MapQuality {
  std::size_t voxels = 0;
  double precision = 0;                          // of the voxels, the share near a true surface
  std::vector<std::pair<std::string, double>> recall;  // per region: true surface covered by a voxel
};

struct Check {
  std::string name;
  double value = 0, limit = 0;
  bool pass = false;
  std::string text;  // how it reads: "0.04 m <= 0.1 m"
};

struct Metrics {
  double duration_s = 0;
  std::optional<double> rmse_fpvi_m, rmse_apvi_m;
  std::size_t fpvi_steps = 0, apvi_steps = 0;
  std::vector<double> mode_switch_t_s;
  std::optional<double> goal_placed_t_s, goal_reached_t_s;
  bool goal_reached = false;             // the planner said REACHED and the true pose agreed
  bool goal_reported_reached = false;    // the planner said REACHED
  std::optional<double> goal_true_distance_m;  // true pose to the goal when the planner said REACHED
  std::optional<double> min_clearance_m;  // true pose to the nearest surface, less the body radius
  std::uint64_t collisions = 0;
  bool collisions_known = false;
  std::vector<double> planner_paused_t_s, planner_resumed_t_s;
  std::optional<double> max_path_deviation_m;      // from the path in effect, in APVI
  std::optional<double> max_first_path_deviation_m;  // from the first APVI path
  MapQuality robot, device, merged;
  Percentiles cloud_to_local_s;
  // The pull's chain (Recording::PullChain): each hop, and headset input to the setpoint at the vehicle.
  Percentiles input_to_force_s, force_to_step_s, step_to_setpoint_s, input_to_setpoint_s;
  // The true pose's delay behind the command (response_delays), one per window, and its percentiles.
  ResponseDelays vehicle_response;
  Percentiles vehicle_delay_s;
  struct ServiceSummary {
    std::string name;
    unsigned restarts = 0;
    std::uint64_t rejected = 0;
    int worst_state = 0;
    std::string message;
  };
  std::vector<ServiceSummary> services;
  // Processes that went down (faults the launcher injected, or crashes), seconds into the recording.
  struct Outage {
    std::string process;
    double down_s = 0;
    std::optional<double> up_s;
    bool fault = false;
    double drift_m = 0;                    // how far the drone moved while it was down
    std::optional<double> map_recovered;   // mapping: voxels after / voxels before
    // From ready to the first sign of work (see max_work_resumed_s); unset when none came, or when
    // the process has no such sign here (planning, which FPVI does not use).
    std::optional<double> work_resumed_s;
    bool work_observable = false;
  };
  std::vector<Outage> outages;
  // The headset's link drops (sim/events link_down .. link_up).
  struct LinkDrop {
    double down_s = 0;
    std::optional<double> up_s;
    double max_user_force_n = 0;  // from the lease's end until the link came back
    bool held = true;             // every control step in that stretch was HOLD
    // p_c's largest acceleration (m/s^2), from control/state's commanded velocity, from the drop
    // until 1 s after the hold ended; unset when the recording has no commanded velocity.
    std::optional<double> max_command_accel_m_s2;
    double max_resume_step_m = 0;  // largest p_c step in the 3 s after it came back
  };
  std::vector<LinkDrop> link_drops;
  // Resident memory after warm-up: the sample at the warm-up's end against the mean of the last three.
  struct MemoryGrowth {
    std::string process;
    double at_warmup_mib = 0, at_end_mib = 0, growth = 0;
  };
  std::vector<MemoryGrowth> memory;
  std::vector<Check> checks;
  bool pass = false;
};

// processes: what `mri launch` measured per process (name, restarts, cpu, memory); may be empty.
// The metrics, then the pass checks on them (evaluate_checks), in m.checks and m.pass.
Metrics compute_metrics(const Recording& rec, const ReportSpec& spec, const std::vector<ProcessStats>& processes = {});
// The scenario's pass criteria evaluated on the metrics (compute_metrics calls it).
std::vector<Check> evaluate_checks(const Recording& rec, const ReportSpec& spec, const Metrics& m,
                                   const std::vector<ProcessStats>& processes = {});
// Root mean square of |a_i - b_i| over the rows where select(i) holds; nullopt when none does.
std::optional<double> rmse(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                           const std::vector<bool>& select);
// Surface samples of the world, spacing apart, on faces that are not inside another obstacle.
std::vector<Eigen::Vector3d> surface_samples(const World& world, double spacing_m);
MapQuality map_quality(const std::vector<RecordedVoxel>& voxels, std::uint32_t source_mask, double resolution_m,
                       const World& world, const std::vector<Region>& regions, double tolerance_m);

// The report's plots as SVG: Fig. 4 (forces, positions; damping and theta when there was APVI) and
// Fig. 5 (the x-y plane).
struct ReportFigures {
  std::string forces, positions, damping, xy, pull_chain, vehicle_response;
};
ReportFigures report_figures(const Recording& rec, const ReportSpec& spec, const Metrics& m);

nlohmann::json report_json(const ReportSpec& spec, const Metrics& m, const std::vector<ProcessStats>& processes);
std::string report_html(const Recording& rec, const ReportSpec& spec, const Metrics& m, const std::vector<ProcessStats>& processes);

}  // namespace mri::sim
