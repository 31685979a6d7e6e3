#include "campaign_cmd.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "closed_loop.hpp"
#include "config/config.hpp"
#include "svg_plot.hpp"

#ifndef MRI_SOURCE_DIR
#define MRI_SOURCE_DIR "."
#endif

namespace mri::tools {

namespace {

int usage() {
  std::cerr << "usage: mri campaign [--episodes N] [--seed S] [--jobs J] [--out DIR] [--resume]\n"
               "       mri campaign --replay SEED [--trace FILE.csv]\n"
               "  N randomised episodes (default 200) of the whole control loop in one process at the shipped\n"
               "  settings (MRI_CONFIG_DIR or the source tree's config/), seeds S .. S+N-1 (default 1), on J\n"
               "  threads (default: the number of cores). Writes DIR/campaign.json and DIR/campaign.html\n"
               "  (default DIR: campaign), and each episode as it ends to DIR/episodes.jsonl. --resume keeps\n"
               "  the episodes of an interrupted run in DIR/episodes.jsonl and runs the rest; it refuses when\n"
               "  the program, the settings, S or N differ. Exit status 1 when any episode collided.\n";
  return 64;
}

std::string config_dir() {
  if (const char* v = std::getenv("MRI_CONFIG_DIR"); v && *v) return v;
  return std::string(MRI_SOURCE_DIR) + "/config";
}

nlohmann::json to_json(const sim::EpisodeResult& r) {
  return {{"seed", r.seed},
          {"collisions", r.collisions},
          {"min_clearance_m", r.min_clearance_m},
          {"worst_position_m", {r.worst_position.x(), r.worst_position.y(), r.worst_position.z()}},
          {"worst_time_s", r.worst_time_s},
          {"max_speed_m_s", r.max_speed_m_s},
          {"flight_s", r.flight_s},
          {"distance_flown_m", r.distance_flown_m},
          {"max_command_acceleration_m_s2", r.max_command_acceleration_m_s2},
          {"max_command_acceleration_time_s", r.max_command_acceleration_time_s},
          {"command_over_limit_steps", r.command_over_limit_steps},
          {"cpu_s", r.cpu_s},
          {"occupied_voxels", r.occupied_voxels},
          {"unknown_border_cells", r.unknown_border_cells},
          {"apvi", r.apvi}};
}

sim::EpisodeResult from_json(const nlohmann::json& j) {
  sim::EpisodeResult r;
  r.seed = j.at("seed").get<std::uint64_t>();
  r.collisions = j.at("collisions").get<int>();
  r.min_clearance_m = j.at("min_clearance_m").get<double>();
  const auto& w = j.at("worst_position_m");
  r.worst_position = Eigen::Vector3d(w.at(0).get<double>(), w.at(1).get<double>(), w.at(2).get<double>());
  r.worst_time_s = j.at("worst_time_s").get<double>();
  r.max_speed_m_s = j.at("max_speed_m_s").get<double>();
  r.flight_s = j.at("flight_s").get<double>();
  r.distance_flown_m = j.at("distance_flown_m").get<double>();
  r.max_command_acceleration_m_s2 = j.at("max_command_acceleration_m_s2").get<double>();
  r.max_command_acceleration_time_s = j.at("max_command_acceleration_time_s").get<double>();
  r.command_over_limit_steps = j.at("command_over_limit_steps").get<int>();
  r.cpu_s = j.at("cpu_s").get<double>();
  r.occupied_voxels = j.at("occupied_voxels").get<std::size_t>();
  r.unknown_border_cells = j.at("unknown_border_cells").get<std::size_t>();
  r.apvi = j.at("apvi").get<bool>();
  return r;
}

// What decides an episode's outcome besides its seed: this program and the shipped settings. A
// campaign is resumed only where both are the same (FNV-1a over the bytes of each).
std::string fingerprint(const std::string& dir) {
  std::uint64_t h = 1469598103934665603ull;
  auto add_file = [&](const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    char buf[1 << 16];
    while (f.read(buf, sizeof buf) || f.gcount() > 0) {
      for (std::streamsize i = 0; i < f.gcount(); ++i) h = (h ^ static_cast<unsigned char>(buf[i])) * 1099511628211ull;
      if (!f) break;
    }
    h = (h ^ 0xff) * 1099511628211ull;  // a file boundary
  };
  add_file("/proc/self/exe");
  for (const char* name : {"admittance.yaml", "mapping.yaml", "headset_gateway.yaml"}) add_file(dir + "/" + name);
  std::ostringstream out;
  out << std::hex << std::setw(16) << std::setfill('0') << h;
  return out.str();
}

std::string histogram_svg(const std::vector<sim::EpisodeResult>& results) {
  double lo = 0, hi = 0.5;
  for (const auto& r : results) {
    lo = std::min(lo, std::floor(r.min_clearance_m * 50) / 50);
    hi = std::max(hi, std::min(3.0, r.min_clearance_m));
  }
  const double bin = 0.02;
  const int bins = std::max(1, static_cast<int>(std::ceil((hi - lo) / bin)));
  std::vector<double> counts(static_cast<std::size_t>(bins), 0);
  for (const auto& r : results) {
    const int b = std::clamp(static_cast<int>((std::min(hi, r.min_clearance_m) - lo) / bin), 0, bins - 1);
    counts[static_cast<std::size_t>(b)] += 1;
  }
  sim::SvgPlot plot("Minimum true clearance per episode (body radius off)", "clearance (m)", "episodes");
  double top = 1;
  for (int b = 0; b < bins; ++b) {
    const double x0 = lo + b * bin, x1 = x0 + bin, c = counts[static_cast<std::size_t>(b)];
    top = std::max(top, c);
    if (c > 0) plot.polygon({x0, x0, x1, x1}, {0, c, c, 0}, "#4a7bd0");
  }
  plot.vertical(0.0, "#c03030", "contact");
  plot.x_range(lo, hi);
  plot.y_range(0, top * 1.1);
  return plot.svg();
}

}  // namespace

int campaign_command(int argc, char** argv) {
  long episodes = 200;
  unsigned long long seed = 1;
  long replay = -1;
  unsigned jobs = std::max(1u, std::thread::hardware_concurrency());
  std::string out_dir = "campaign";
  std::string trace_path;
  bool resume = false;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (a == "--episodes" && (v = value())) episodes = std::atol(v);
    else if (a == "--seed" && (v = value())) seed = std::strtoull(v, nullptr, 10);
    else if (a == "--jobs" && (v = value())) jobs = static_cast<unsigned>(std::max(1, std::atoi(v)));
    else if (a == "--out" && (v = value())) out_dir = v;
    else if (a == "--replay" && (v = value())) replay = std::atol(v);
    else if (a == "--trace" && (v = value())) trace_path = v;
    else if (a == "--resume") resume = true;
    else return usage();
  }
  if (episodes < 1 || episodes > 10000000) {
    std::cerr << "mri campaign: --episodes must be in 1..10000000, not " << episodes << "\n";
    return 64;
  }
  sim::LoopParams params;
  try {
    params = sim::shipped_loop_params(config_dir());
  } catch (const std::exception& e) {
    std::cerr << "mri campaign: " << e.what() << "\n";
    return 78;
  }
  if (replay >= 0) {
    std::vector<sim::TraceRow> trace;
    const sim::EpisodeResult r =
        sim::run_episode(sim::random_episode(static_cast<std::uint64_t>(replay), params.takeoff_clear_radius_m), params, trace_path.empty() ? nullptr : &trace);
    std::cout << to_json(r).dump(2) << "\n";
    if (!trace_path.empty()) {
      std::ofstream f(trace_path);
      f << "t_s,x,y,z,vx,vy,vz,cx,cy,cz,cvx,cvy,cvz,mx,my,mz,clearance_m,keep_out_clearance_m,governed,pinched\n";
      for (const auto& row : trace) {
        f << row.t_s;
        for (const Eigen::Vector3d* v : {&row.position, &row.velocity, &row.command, &row.command_velocity, &row.marker})
          f << "," << v->x() << "," << v->y() << "," << v->z();
        f << "," << row.clearance_m << "," << std::min(row.keep_out_clearance_m, 1e9) << "," << row.governed << "," << row.pinched << "\n";
      }
      std::cerr << "mri campaign: trace of " << trace.size() << " control steps in " << trace_path << "\n";
    }
    return r.collisions ? 1 : 0;
  }

  std::vector<sim::EpisodeResult> results(static_cast<std::size_t>(episodes));
  std::vector<char> have(static_cast<std::size_t>(episodes), 0);
  std::filesystem::create_directories(out_dir);
  const std::string log_path = out_dir + "/episodes.jsonl";
  const nlohmann::json header = {{"campaign", {{"first_seed", seed}, {"episodes", episodes}, {"fingerprint", fingerprint(config_dir())}}}};
  long resumed = 0;
  if (resume) {
    std::ifstream in(log_path);
    std::string line;
    if (!in || !std::getline(in, line)) {
      std::cerr << "mri campaign: --resume: no " << log_path << " to resume\n";
      return 64;
    }
    const nlohmann::json had = nlohmann::json::parse(line, nullptr, false);
    if (had.is_discarded() || had != header) {
      std::cerr << "mri campaign: --resume: " << log_path << " is of another campaign: " << line << "; this one is " << header.dump()
                << " (the fingerprint covers this program and the shipped admittance, mapping and gateway settings)\n";
      return 64;
    }
    long skipped = 0;
    while (std::getline(in, line)) {
      const nlohmann::json e = nlohmann::json::parse(line, nullptr, false);
      try {
        const sim::EpisodeResult r = from_json(e);
        const long i = static_cast<long>(r.seed - seed);
        if (r.seed < seed || i >= episodes || have[static_cast<std::size_t>(i)]) throw std::out_of_range("seed");
        results[static_cast<std::size_t>(i)] = r;
        have[static_cast<std::size_t>(i)] = 1;
        ++resumed;
      } catch (const std::exception&) {
        ++skipped;  // a line cut short when the run was stopped, or not an episode of this campaign
      }
    }
    std::cerr << "mri campaign: resuming: " << resumed << " of " << episodes << " episodes done already";
    if (skipped) std::cerr << ", " << skipped << " unreadable lines skipped (they run again)";
    std::cerr << "\n";
  }
  std::ofstream log;
  if (resume) {
    log.open(log_path, std::ios::app);
  } else {
    log.open(log_path, std::ios::trunc);
    log << header.dump() << "\n" << std::flush;
  }
  if (!log) {
    std::cerr << "mri campaign: cannot write " << log_path << "\n";
    return 73;
  }
  std::mutex log_mutex;
  std::vector<long> todo;
  for (long i = 0; i < episodes; ++i)
    if (!have[static_cast<std::size_t>(i)]) todo.push_back(i);
  const long to_run = static_cast<long>(todo.size());
  std::atomic<long> next{0}, done{0};
  const auto start = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (long n; (n = next.fetch_add(1)) < to_run;) {
      const long i = todo[static_cast<std::size_t>(n)];
      const sim::EpisodeResult r = sim::run_episode(sim::random_episode(seed + static_cast<unsigned long long>(i), params.takeoff_clear_radius_m), params);
      results[static_cast<std::size_t>(i)] = r;
      {
        std::lock_guard<std::mutex> lock(log_mutex);
        log << to_json(r).dump() << "\n" << std::flush;
      }
      done.fetch_add(1);
    }
  };
  std::vector<std::thread> threads;
  jobs = static_cast<unsigned>(std::max<long>(1, std::min<long>(jobs, to_run)));
  for (unsigned j = 0; j < jobs; ++j) threads.emplace_back(worker);
  // Progress: a bar, episodes per second, and the time left.
  for (;;) {
    const long d = done.load();
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const int width = 30, filled = static_cast<int>(width * (resumed + d) / episodes);
    std::cerr << "\r[" << std::string(static_cast<std::size_t>(filled), '#') << std::string(static_cast<std::size_t>(width - filled), '.')
              << "] " << resumed + d << "/" << episodes;
    if (d > 0) std::cerr << "  " << std::fixed << std::setprecision(1) << elapsed << " s, about " << elapsed / d * (to_run - d) << " s left   ";
    std::cerr << std::flush;
    if (d >= to_run) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  std::cerr << "\n";
  for (auto& t : threads) t.join();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  // The margin the safety layer promises beyond the body: its inflation less the body's radius.
  const double margin_m = params.controller.safety.inflation_m - params.robot_radius_m;
  long collided = 0, collisions = 0, over_limit = 0, inside_margin = 0;
  double simulated_s = 0, cpu_s = 0, worst_accel = 0;
  std::uint64_t worst_accel_seed = 0;
  for (const auto& r : results) {
    collided += r.collisions > 0;
    collisions += r.collisions;
    simulated_s += r.flight_s;
    cpu_s += r.cpu_s;
    over_limit += r.command_over_limit_steps > 0;
    inside_margin += r.min_clearance_m < margin_m;
    if (r.max_command_acceleration_m_s2 > worst_accel) {
      worst_accel = r.max_command_acceleration_m_s2;
      worst_accel_seed = r.seed;
    }
  }
  std::vector<sim::EpisodeResult> worst = results;
  std::sort(worst.begin(), worst.end(), [](const auto& a, const auto& b) { return a.min_clearance_m < b.min_clearance_m; });
  worst.resize(std::min<std::size_t>(10, worst.size()));

  nlohmann::json j;
  j["episodes"] = episodes;
  j["first_seed"] = seed;
  j["collided_episodes"] = collided;
  j["collisions"] = collisions;
  j["wall_s"] = wall_s;  // this run; resumed episodes ran earlier
  j["resumed_episodes"] = resumed;
  j["cpu_s"] = cpu_s;    // every episode's CPU time, resumed ones included
  j["simulated_s"] = simulated_s;
  j["jobs"] = jobs;
  j["max_command_acceleration_m_s2"] = worst_accel;
  j["max_command_acceleration_seed"] = worst_accel_seed;
  j["command_over_limit_episodes"] = over_limit;
  j["command_acceleration_limit_m_s2"] = params.controller.safety.max_acceleration_m_s2;
  j["min_clearance_m"] = worst.empty() ? 0.0 : worst.front().min_clearance_m;
  j["obstacle_margin_m"] = margin_m;
  j["inside_margin_episodes"] = inside_margin;  // nearer than the margin to something, body excluded
  j["worst"] = nlohmann::json::array();
  for (const auto& r : worst) j["worst"].push_back(to_json(r));
  j["episode_results"] = nlohmann::json::array();
  for (const auto& r : results) j["episode_results"].push_back(to_json(r));

  std::ofstream(out_dir + "/campaign.json") << j.dump(1) << "\n";
  std::ostringstream html;
  html << "<!doctype html><html><head><meta charset=\"utf-8\"><title>MRI campaign</title>"
          "<style>body{font-family:sans-serif;max-width:900px;margin:2em auto}td,th{padding:2px 10px;text-align:left}</style>"
          "</head><body><h1>Randomised closed-loop campaign</h1>"
       << "<p>" << episodes << " episodes, seeds " << seed << " to " << seed + static_cast<unsigned long long>(episodes) - 1
       << ", at the shipped settings; " << std::fixed << std::setprecision(0) << simulated_s << " s simulated in "
       << std::setprecision(1) << wall_s << " s on " << jobs << " threads";
  if (resumed) html << " (" << resumed << " episodes resumed from an earlier run)";
  html << "; " << std::setprecision(0) << cpu_s << " s of CPU in all.</p>"
       << "<p>The setpoint's largest velocity change per control step: " << std::setprecision(1) << worst_accel << " m/s&sup2; (seed "
       << worst_accel_seed << ") against the limit of " << params.controller.safety.max_acceleration_m_s2 << " m/s&sup2;; "
       << over_limit << " episodes exceeded the limit in at least one step.</p>"
       << "<p><b>" << (collided ? "FAIL" : "PASS") << "</b>: " << collided << " episodes with a collision (" << collisions
       << " collisions); " << inside_margin << " episodes came nearer than the " << std::setprecision(2) << margin_m
       << " m margin.</p>" << histogram_svg(results)
       << "<h2>The worst episodes</h2><p>Replay one exactly with <code>mri campaign --replay SEED</code>.</p>"
          "<table><tr><th>seed</th><th>min clearance (m)</th><th>where (m)</th><th>when (s)</th><th>mode</th><th>collisions</th></tr>";
  for (const auto& r : worst)
    html << "<tr><td>" << r.seed << "</td><td>" << std::setprecision(3) << r.min_clearance_m << "</td><td>(" << std::setprecision(2)
         << r.worst_position.x() << ", " << r.worst_position.y() << ", " << r.worst_position.z() << ")</td><td>" << std::setprecision(1)
         << r.worst_time_s << "</td><td>" << (r.apvi ? "APVI" : "FPVI") << "</td><td>" << r.collisions << "</td></tr>";
  html << "</table></body></html>\n";
  std::ofstream(out_dir + "/campaign.html") << html.str();

  std::cout << std::fixed << "mri campaign: " << episodes << " episodes in " << std::setprecision(1) << wall_s << " s (" << std::setprecision(0)
            << simulated_s << " s simulated): " << collided << " with a collision; minimum clearance " << std::setprecision(3)
            << j["min_clearance_m"].get<double>() << " m (seed " << (worst.empty() ? 0 : worst.front().seed) << "), " << inside_margin
            << " episodes inside the " << std::setprecision(2) << margin_m << " m margin; " << std::setprecision(0)
            << cpu_s << " s of CPU" << (resumed ? " with the resumed episodes" : "") << "; setpoint acceleration up to " << std::setprecision(1)
            << worst_accel << " m/s^2 (seed " << worst_accel_seed << "), " << over_limit << " episodes above "
            << params.controller.safety.max_acceleration_m_s2 << " m/s^2\n"
            << "  " << out_dir << "/campaign.html\n  " << out_dir << "/campaign.json\n";
  return collided ? 1 : 0;
}

}  // namespace mri::tools
