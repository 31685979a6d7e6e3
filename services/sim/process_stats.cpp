#include "process_stats.hpp"

#include <stdexcept>

namespace mri::sim {

using Json = nlohmann::json;

Json to_json(const std::vector<ProcessStats>& processes) {
  Json out = Json::array();
  for (const ProcessStats& p : processes) {
    Json outages = Json::array();
    for (const Outage& o : p.outages)
      outages.push_back({{"down_ns", o.down_ns}, {"up_ns", o.up_ns ? Json(o.up_ns) : Json(nullptr)}, {"fault", o.fault}});
    out.push_back({{"name", p.name},
                   {"outages", outages},
                   {"rss_mib", p.rss_mib},
                   {"restarts", p.restarts},
                   {"cpu_s", p.cpu_s},
                   {"wall_s", p.wall_s},
                   {"cpu_percent", p.cpu_percent()},
                   {"max_rss_mib", p.max_rss_mib},
                   {"exit_status", p.last_status}});
  }
  return out;
}

std::vector<ProcessStats> process_stats_from_json(const Json& j) {
  if (!j.is_array()) throw std::runtime_error("processes: not a list");
  std::vector<ProcessStats> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const Json& e = j[i];
    const std::string where = "processes[" + std::to_string(i) + "]";
    try {
      ProcessStats p;
      p.name = e.at("name").get<std::string>();
      for (const Json& o : e.at("outages"))
        p.outages.push_back({o.at("down_ns").get<long long>(), o.at("up_ns").is_null() ? 0 : o.at("up_ns").get<long long>(),
                             o.at("fault").get<bool>()});
      for (const Json& s : e.at("rss_mib")) p.rss_mib.emplace_back(s.at(0).get<double>(), s.at(1).get<double>());
      p.restarts = e.at("restarts").get<unsigned>();
      p.cpu_s = e.at("cpu_s").get<double>();
      p.wall_s = e.at("wall_s").get<double>();
      p.max_rss_mib = e.at("max_rss_mib").get<double>();
      p.last_status = e.at("exit_status").get<int>();
      out.push_back(std::move(p));
    } catch (const Json::exception& x) {
      throw std::runtime_error(where + ": " + x.what());
    }
  }
  return out;
}

}  // namespace mri::sim
