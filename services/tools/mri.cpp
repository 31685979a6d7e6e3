// The `mri` command: topics, launching, and (as the project grows) simulation and map tools.
#include <cstring>
#include <iostream>
#include <string>

#include "bag_cmd.hpp"
#include "launcher.hpp"
#include "map_cmd.hpp"
#include "msgs_cmd.hpp"
#include "campaign_cmd.hpp"
#include "config_check.hpp"
#include "px4_cmd.hpp"
#include "sim_cmd.hpp"
#include "topic_cmd.hpp"

namespace {
void usage() {
  std::cout << "usage: mri <command> [args]\n"
               "  topic list                 topics seen through DDS discovery, with types and QoS\n"
               "  topic echo <topic>         print samples readably\n"
               "  topic hz <topic>           rate, jitter and sample size\n"
               "  record [topic...] -o f.mcap  record topics into an MCAP file (ros2 profile; --recover completes one)\n"
               "  play f.mcap [--rate R]     republish a recording with its timing and QoS\n"
               "  launch <file.yaml>         start, supervise and stop a set of processes\n"
               "  map save <dir>             save the live map (map.bt, mesh.ply); the service saves its own\n"
               "  map export <f.mrimap> <dir>  a saved map as map.bt, map.ot (octovis) and mesh.ply\n"
               "  map clear                  forget the map\n"
               "  sim [scenario]             the full simulation with its report (mri sim --help)\n"
               "  campaign [--episodes N]    randomised closed-loop episodes at the shipped settings (mri campaign --help)\n"
               "  px4 status|offboard|hold|land|arm|disarm   PX4's state and mode requests (mri px4 --help)\n"
               "  config check <dir>         the services' configs in dir, each and against the others\n"
               "  msgs list|show|json|export the message types as ROS 2 sees them; mri_msgs as a ROS 2 package\n"
               "  shm clean                  remove the shared-memory files killed processes left in /dev/shm\n"
               "Run a command with --help-less arguments to see its own usage.\n";
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "--help")) {
    usage();
    return argc < 2 ? 64 : 0;
  }
  const std::string command = argv[1];
  if (command == "topic") return mri::tools::topic_command(argc - 2, argv + 2);
  if (command == "record") return mri::tools::record_command(argc - 2, argv + 2);
  if (command == "play") return mri::tools::play_command(argc - 2, argv + 2);
  if (command == "launch") return mri::tools::launch_command(argc - 2, argv + 2);
  if (command == "sim") return mri::tools::sim_command(argc - 2, argv + 2);
  if (command == "map") return mri::tools::map_command(argc - 2, argv + 2);
  if (command == "campaign") return mri::tools::campaign_command(argc - 2, argv + 2);
  if (command == "px4") return mri::tools::px4_command(argc - 2, argv + 2);
  if (command == "config") return mri::tools::config_command(argc - 2, argv + 2);
  if (command == "msgs") return mri::tools::msgs_command(argc - 2, argv + 2);
  if (command == "shm" && argc == 3 && !std::strcmp(argv[2], "clean")) {
    std::cout << "mri shm clean: removed " << mri::tools::clean_stale_shm() << " stale files from /dev/shm\n";
    return 0;
  }
  std::cerr << "mri: unknown command '" << command << "'\n";
  usage();
  return 64;
}
