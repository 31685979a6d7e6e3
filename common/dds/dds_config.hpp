// Where a service's DDS participant lives: domain, namespace, QoS file and transport profile.
#pragma once

#include <string>

#include "config/config.hpp"

namespace mri::dds {

struct DdsConfig {
  int domain_id = 0;                       // DDS domain, 0..232 (environment MRI_DOMAIN_ID overrides)
  std::string ns = "/mri";                 // ROS namespace of every topic (MRI_NAMESPACE overrides)
  std::string qos_file;                    // Fast DDS XML profiles; empty: MRI_QOS_FILE, /etc/mri, source tree
  std::string participant_profile = "mri_local";  // transport profile in qos_file (MRI_DDS_PROFILE overrides)
  // DDS Security: a folder made by deploy/security/make-pki.sh; empty: off (MRI_SECURITY_DIR overrides).
  // The participant authenticates as <identity>.cert.pem with <identity>.permissions.p7s.
  std::string security_dir;
  std::string security_identity;  // empty: the participant's name (MRI_SECURITY_IDENTITY overrides)
  // The ROS 2 graph: each participant publishes ros_discovery_info as one node named after it, so
  // that `ros2 node list` shows /mri/mapping and so on. The distribution sets the layout of a GID
  // (char[24] to Iron, char[16] from Jazzy); MRI_ROS_DISTRO overrides.
  bool ros_graph = true;
  std::string ros_distro = "humble";  // humble, iron, jazzy, kilted or rolling

  // Reads the `dds` map of a service config.
  void load(config::Node node);
  // Applies MRI_DOMAIN_ID, MRI_NAMESPACE, MRI_QOS_FILE, MRI_DDS_PROFILE, MRI_SECURITY_DIR,
  // MRI_SECURITY_IDENTITY; throws config::Error on bad values.
  void apply_environment();
  void validate(const config::Node& node) const;
  // The QoS file to load, after the fallbacks above.
  std::string resolved_qos_file() const;
};

// "/mri" + "control/setpoint" -> "rt/mri/control/setpoint"; names starting with "/" ignore the namespace.
std::string wire_topic_name(const std::string& ns, const std::string& topic);
// Checks a ROS namespace: starts with '/', made of [A-Za-z0-9_/], no "//", no trailing '/' (except "/").
bool valid_namespace(const std::string& ns);

}  // namespace mri::dds
