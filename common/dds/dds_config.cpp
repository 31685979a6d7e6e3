#include "dds/dds_config.hpp"

#include <sys/stat.h>

#include <cstdlib>

#ifndef MRI_SOURCE_QOS_FILE
#define MRI_SOURCE_QOS_FILE ""
#endif

namespace mri::dds {

bool valid_namespace(const std::string& ns) {
  if (ns.empty() || ns[0] != '/') return false;
  if (ns.size() > 1 && ns.back() == '/') return false;
  for (std::size_t i = 0; i < ns.size(); ++i) {
    const char c = ns[i];
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '/';
    if (!ok) return false;
    if (c == '/' && i + 1 < ns.size() && ns[i + 1] == '/') return false;
  }
  return true;
}

std::string wire_topic_name(const std::string& ns, const std::string& topic) {
  if (!topic.empty() && topic[0] == '/') return "rt" + topic;
  if (ns == "/") return "rt/" + topic;
  return "rt" + ns + "/" + topic;
}

void DdsConfig::load(config::Node node) {
  node.read("domain_id", domain_id, 0, 232);
  node.read("namespace", ns);
  node.read("qos_file", qos_file);
  node.read("participant_profile", participant_profile);
  node.read("security_dir", security_dir);
  node.read("security_identity", security_identity);
  node.read("ros_graph", ros_graph);
  node.read_choice("ros_distro", ros_distro, {"humble", "iron", "jazzy", "kilted", "rolling"});
  validate(node);
}

void DdsConfig::validate(const config::Node& node) const {
  config::require(domain_id >= 0 && domain_id <= 232, node, "domain_id",
                  "must be in [0, 232], got " + std::to_string(domain_id));
  config::require(valid_namespace(ns), node, "namespace",
                  "must be a ROS namespace like /mri or /drone1 ([A-Za-z0-9_/], leading '/'), got '" + ns + "'");
  config::require(!participant_profile.empty(), node, "participant_profile", "must not be empty");
}

void DdsConfig::apply_environment() {
  if (const char* v = std::getenv("MRI_DOMAIN_ID"); v && *v) {
    char* end = nullptr;
    const long id = std::strtol(v, &end, 10);
    if (*end != '\0' || id < 0 || id > 232)
      throw config::Error(std::string("environment: MRI_DOMAIN_ID: must be an integer in [0, 232], got '") + v + "'");
    domain_id = static_cast<int>(id);
  }
  if (const char* v = std::getenv("MRI_NAMESPACE"); v && *v) {
    if (!valid_namespace(v))
      throw config::Error(std::string("environment: MRI_NAMESPACE: must be a ROS namespace like /mri, got '") + v + "'");
    ns = v;
  }
  if (const char* v = std::getenv("MRI_QOS_FILE"); v && *v) qos_file = v;
  if (const char* v = std::getenv("MRI_DDS_PROFILE"); v && *v) participant_profile = v;
  if (const char* v = std::getenv("MRI_SECURITY_DIR"); v && *v) security_dir = v;
  if (const char* v = std::getenv("MRI_SECURITY_IDENTITY"); v && *v) security_identity = v;
  if (const char* v = std::getenv("MRI_ROS_DISTRO"); v && *v) {
    const std::string d = v;
    if (d != "humble" && d != "iron" && d != "jazzy" && d != "kilted" && d != "rolling")
      throw config::Error("environment: MRI_ROS_DISTRO: humble, iron, jazzy, kilted or rolling, got '" + d + "'");
    ros_distro = d;
  }
}

std::string DdsConfig::resolved_qos_file() const {
  if (!qos_file.empty()) return qos_file;
  if (const char* v = std::getenv("MRI_QOS_FILE"); v && *v) return v;
  struct stat st {};
  if (::stat("/etc/mri/qos/mri_qos.xml", &st) == 0) return "/etc/mri/qos/mri_qos.xml";
  return MRI_SOURCE_QOS_FILE;
}

}  // namespace mri::dds
