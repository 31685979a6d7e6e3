// The docker-compose file of a launch file: the same processes, one container each, over UDP with a
// discovery server.
#include <sstream>
#include <string>

#include "launcher.hpp"

namespace mri::tools {

namespace {
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}
}  // namespace

std::string compose_file(const LaunchSpec& spec, const std::string& launch_path) {
  std::ostringstream o;
  o << "# Generated from " << launch_path << " by `mri launch " << launch_path << " --compose`.\n"
    << "# Do not edit: change the launch file and generate again (tests/deploy checks that they agree).\n"
    << "# The same processes with the same arguments as `mri sim` runs natively, one container each, over\n"
    << "# UDP (containers share no /dev/shm) with a discovery server. See docs/deployment.md, \"The simulation in containers\".\n"
    << "version: \"3.8\"\n"
    << "x-mri: &mri\n"
    << "  image: mri:latest\n"
    << "  build: {context: .., dockerfile: deploy/docker/Dockerfile}\n"
    << "  environment:\n"
    << "    MRI_DOMAIN_ID: \"${MRI_DOMAIN_ID:-0}\"\n"
    << "    MRI_NAMESPACE: \"${MRI_NAMESPACE:-/mri}\"\n"
    << "    MRI_DDS_PROFILE: mri_lan\n"
    << "    MRI_QOS_FILE: /opt/mri/config/qos/mri_qos.xml\n"
    << "    ROS_DISCOVERY_SERVER: \"discovery:11811\"\n"
    << "  volumes:\n"
    << "    # The run's configs (mri sim --prepare) and what they name, at the same paths as on the host.\n"
    << "    - \"${MRI_SIM_DIR:?set MRI_SIM_DIR to the folder of mri sim --prepare}:${MRI_SIM_DIR}\"\n"
    << "    - \"${MRI_SOURCE_DIR:?set MRI_SOURCE_DIR to the source tree}/config:${MRI_SOURCE_DIR}/config:ro\"\n"
    << "    - \"${MRI_SOURCE_DIR}/services/headset_gateway/web:${MRI_SOURCE_DIR}/services/headset_gateway/web:ro\"\n"
    << "  networks: [mri]\n"
    << "services:\n"
    << "  discovery:\n"
    << "    <<: *mri\n"
    << "    command: [fastdds, discovery, -i, \"0\", -l, 0.0.0.0, -p, \"11811\"]\n";
  for (const auto& p : spec.processes) {
    o << "  " << p.name << ":\n    <<: *mri\n    command: [";
    for (std::size_t i = 0; i < p.command.size(); ++i) o << (i ? ", " : "") << quoted(p.command[i]);
    o << "]\n";
    o << "    restart: " << (p.restart == RestartPolicy::always ? "always" : p.restart == RestartPolicy::on_failure ? "on-failure" : "\"no\"") << "\n";
    o << "    depends_on: [discovery]\n";
    if (!p.env.empty()) {
      o << "    environment:\n";
      for (const auto& e : p.env) {
        const auto eq = e.find('=');
        o << "      " << e.substr(0, eq) << ": " << quoted(e.substr(eq + 1)) << "\n";
      }
    }
    if (p.nice < 0) {
      // A process that runs above normal priority on the board (the admittance, whose control loop
      // runs SCHED_FIFO) gets what its unit grants: CAP_SYS_NICE and real-time priorities up to 80.
      o << "    cap_add: [SYS_NICE]\n    ulimits:\n      rtprio: 80\n";
    }
    if (!p.publish.empty()) {
      o << "    ports:\n";
      for (const auto& port : p.publish) o << "      - " << quoted(port + ":" + port) << "\n";
    }
  }
  o << "networks:\n  mri: {}\n";
  return o.str();
}

}  // namespace mri::tools
