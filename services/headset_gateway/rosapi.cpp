#include "rosapi.hpp"

namespace mri::gateway {

std::optional<Json> rosapi_call(const std::string& service, const Json& args_in, const RosapiView& view) {
  const std::string name = !service.empty() && service[0] == '/' ? service.substr(1) : service;
  const Json& args = args_in.is_object() ? args_in : Json::object();
  auto arg = [&](const char* key) { return args.contains(key) && args[key].is_string() ? args[key].get<std::string>() : std::string(); };
  const std::map<std::string, std::string> none;
  const std::map<std::string, std::string>* tables[] = {view.inputs ? view.inputs : &none, view.outputs ? view.outputs : &none};
  if (name == "rosapi/topics") {
    Json names = Json::array(), types = Json::array();
    for (const auto* m : tables)
      for (const auto& [n, t] : *m) {
        names.push_back(n);
        types.push_back(t);
      }
    return Json{{"topics", names}, {"types", types}};
  }
  if (name == "rosapi/topics_for_type") {
    const std::string type = ros2_type(arg("type"));
    Json names = Json::array();
    for (const auto* m : tables)
      for (const auto& [n, t] : *m)
        if (t == type) names.push_back(n);
    return Json{{"topics", names}};
  }
  if (name == "rosapi/topic_type") {
    const std::string topic = arg("topic");
    std::string type;
    for (const auto* m : tables)
      if (auto it = m->find(topic); it != m->end()) type = it->second;
    return Json{{"type", type}};
  }
  if (name == "rosapi/nodes") return Json{{"nodes", view.nodes}};
  if (name == "rosapi/services") {
    Json names = Json::array();
    for (const auto& n : kRosapiServices) names.push_back("/" + n);
    return Json{{"services", names}};
  }
  if (name == "rosapi/get_time") return Json{{"time", {{"sec", view.now_ns / 1000000000}, {"nanosec", view.now_ns % 1000000000}}}};
  return std::nullopt;
}

}  // namespace mri::gateway
