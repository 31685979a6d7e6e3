#include "px4_cmd.hpp"

#include <chrono>
#include <iostream>
#include <mutex>
#include <optional>
#include <thread>

#include "bridge_config.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "px4_wire.hpp"

namespace mri::tools {

namespace {

struct Px4Options {
  dds::DdsConfig dds;
  std::string verb;
  std::string px4_namespace;
  std::string status_topic = dds::px4_topics::vehicle_status.name;
  double wait_s = 5;
  int target_system = 1;
  bool yes = false;
};

void usage() {
  std::cerr << "usage: mri px4 <verb> [--px4-namespace NS] [--status-topic T] [--target-system N] [--wait S] [--yes]\n"
               "  status     PX4's arming state, mode and fail-safe (from fmu/out/vehicle_status_v1)\n"
               "  offboard   ask for offboard (PX4 accepts it only while OffboardControlMode streams)\n"
               "  hold       ask for AUTO_LOITER (hold position)\n"
               "  land       ask PX4 to land where it is\n"
               "  arm        ask PX4 to arm: the propellers spin (needs --yes)\n"
               "  disarm     ask PX4 to disarm (PX4 refuses in flight)\n"
               "A request waits up to 10 s for PX4 to read it, then is repeated every second until PX4\n"
               "reports the state or --wait (5 s) runs out;\n"
               "the exit status is 0 when it does. The pilot's RC and PX4's own checks keep the last word.\n"
               "common: [--domain ID] [--namespace NS] [--profile PARTICIPANT_PROFILE]\n";
}

std::string describe(const px4_msgs::msg::VehicleStatus& s) {
  return std::string(s.arming_state() == px4::kArmingStateArmed ? "armed" : "disarmed") + ", " + px4::nav_state_name(s.nav_state()) +
         " (" + std::to_string(s.nav_state()) + ")" + (s.failsafe() ? ", FAILSAFE" : "");
}

}  // namespace

int px4_command(int argc, char** argv) {
  Px4Options o;
  try {
    o.dds.apply_environment();
    for (int i = 0; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "-h" || a == "--help") {
        usage();
        return 0;
      } else if (a == "--px4-namespace") o.px4_namespace = value();
      else if (a == "--status-topic") o.status_topic = value();
      else if (a == "--target-system") o.target_system = std::stoi(value());
      else if (a == "--wait") o.wait_s = std::stod(value());
      else if (a == "--yes") o.yes = true;
      else if (a == "--domain") o.dds.domain_id = std::stoi(value());
      else if (a == "--namespace") o.dds.ns = value();
      else if (a == "--profile") o.dds.participant_profile = value();
      else if (!a.empty() && a[0] == '-') throw std::invalid_argument("unknown option " + a);
      else if (o.verb.empty()) o.verb = a;
      else throw std::invalid_argument("unexpected argument " + a);
    }
    if (o.verb.empty()) throw std::invalid_argument("missing <verb>");
    if (o.verb != "status" && o.verb != "offboard" && o.verb != "hold" && o.verb != "land" && o.verb != "arm" && o.verb != "disarm")
      throw std::invalid_argument("unknown verb '" + o.verb + "'");
    if (!o.px4_namespace.empty() && (o.px4_namespace[0] != '/' || o.px4_namespace.size() < 2))
      throw std::invalid_argument("--px4-namespace must be empty or like /px4_1, got '" + o.px4_namespace + "'");
    if (o.target_system < 0 || o.target_system > 255) throw std::invalid_argument("--target-system must be 0..255");
    if (!(o.wait_s > 0)) throw std::invalid_argument("--wait must be above 0");
    if (o.verb == "arm" && !o.yes) throw std::invalid_argument("arm spins the propellers: add --yes");
  } catch (const std::exception& e) {
    std::cerr << "mri px4: " << e.what() << "\n";
    usage();
    return 64;
  }

  dds::Participant participant(o.dds, "tools");
  std::mutex mutex;
  std::optional<px4_msgs::msg::VehicleStatus> status;
  dds::Reader<px4_msgs::msg::VehicleStatus> status_reader(
      participant, px4::px4_topic(o.px4_namespace, o.status_topic), dds::QosProfile::px4_out,
      [&](const px4_msgs::msg::VehicleStatus& m, const auto&) {
        std::lock_guard<std::mutex> lock(mutex);
        status = m;
      });
  auto latest = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return status;
  };
  auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_s);
  auto wait_status = [&] {
    while (!latest() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return latest();
  };

  if (o.verb == "status") {
    const auto s = wait_status();
    if (!s) {
      std::cerr << "mri px4: no VehicleStatus on " << status_reader.topic_name() << " within " << o.wait_s
                << " s (is PX4's uXRCE-DDS agent on domain " << o.dds.domain_id << "?)\n";
      return 1;
    }
    std::cout << "PX4: " << describe(*s) << "\n";
    return 0;
  }

  // What to send, and the state that says PX4 took it.
  std::uint32_t command = px4::kCmdDoSetMode;
  float p1 = 1, p2 = 0, p3 = 0;
  std::function<bool(const px4_msgs::msg::VehicleStatus&)> done;
  if (o.verb == "offboard") {
    p2 = px4::kPx4MainModeOffboard;
    done = [](const auto& s) { return s.nav_state() == px4::kNavStateOffboard; };
  } else if (o.verb == "hold") {
    p2 = px4::kPx4MainModeAuto;
    p3 = px4::kPx4AutoSubModeLoiter;
    done = [](const auto& s) { return s.nav_state() == px4::kNavStateAutoLoiter; };
  } else if (o.verb == "land") {
    command = px4::kCmdNavLand;
    p1 = 0;
    done = [](const auto& s) { return s.nav_state() == px4::kNavStateAutoLand; };
  } else {
    command = px4::kCmdArmDisarm;
    p1 = o.verb == "arm" ? 1 : 0;
    const std::uint8_t want = o.verb == "arm" ? px4::kArmingStateArmed : px4::kArmingStateDisarmed;
    done = [want](const auto& s) { return s.arming_state() == want; };
  }
  dds::Writer<px4_msgs::msg::VehicleCommand> writer(participant, px4::px4_topic(o.px4_namespace, dds::px4_topics::vehicle_command.name),
                                                    dds::px4_topics::vehicle_command.profile);
  // Discovery has its own bound: --wait is the time PX4 has to report the state once it reads the request.
  constexpr std::chrono::seconds kDiscovery{10};
  if (!writer.wait_for_matched(1, kDiscovery)) {
    std::cerr << "mri px4: nothing reads " << writer.topic_name() << " within " << kDiscovery.count()
              << " s (is PX4's uXRCE-DDS agent on domain " << o.dds.domain_id << "?)\n";
    return 1;
  }
  deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_s);
  px4::CommandIds ids;
  ids.target_system = o.target_system;
  std::cout << "mri px4: " << o.verb << " -> " << writer.topic_name() << std::flush;
  while (std::chrono::steady_clock::now() < deadline) {
    auto cmd = px4::vehicle_command(command, p1, p2, 0, ids);
    cmd.param3(p3);
    writer.write(cmd);
    std::cout << "." << std::flush;
    for (int k = 0; k < 50 && std::chrono::steady_clock::now() < deadline; ++k) {
      if (const auto s = latest(); s && done(*s)) {
        std::cout << "\nPX4: " << describe(*s) << "\n";
        return 0;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  const auto s = latest();
  std::cout << "\n";
  std::cerr << "mri px4: PX4 did not report " << o.verb << " within " << o.wait_s << " s; it reports "
            << (s ? describe(*s) : std::string("nothing")) << "\n";
  return 1;
}

}  // namespace mri::tools
