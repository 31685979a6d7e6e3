#include "service/runner.hpp"

#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstring>
#include <iostream>

#include "dds/writer.hpp"
#include "log/log.hpp"
#include "msg/stamp.hpp"

namespace mri::service {

namespace {
void usage(const std::string& name) {
  std::cout << "usage: " << name << " [--config FILE] [--log-level debug|info|warn|error]\n"
            << "  --config FILE     YAML config (sections: dds, log, service, " << name << ")\n"
            << "  --log-level LVL   overrides log.level\n"
            << "environment: MRI_DOMAIN_ID, MRI_NAMESPACE, MRI_QOS_FILE, MRI_DDS_PROFILE override the dds section\n";
}

struct CommonConfig {
  dds::DdsConfig dds;
  std::string log_level = "info";
  double status_period_s = 1.0;
};

mri_msgs::msg::ServiceStatus make_status(const std::string& name, const Clock& clock, Nanoseconds started,
                                         std::uint8_t state, const std::string& message, const Counters& counters) {
  mri_msgs::msg::ServiceStatus s;
  s.service(name);
  const Nanoseconds now = clock.now_ns();
  s.header().stamp(msg::to_time(now));
  s.state(state);
  s.message(message);
  s.pid(static_cast<uint32_t>(::getpid()));
  s.uptime_s(to_seconds(now - started));
  for (const auto& [key, value] : counters.snapshot()) {
    mri_msgs::msg::Counter c;
    c.name(key);
    c.value(value);
    s.counters().push_back(c);
  }
  return s;
}
}  // namespace

int parse_arguments(int argc, char** argv, RunnerOptions& options) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      usage(options.name);
      return 0;
    }
    if ((arg == "--config" || arg == "--log-level") && i + 1 < argc) {
      const std::string value = argv[++i];
      if (arg == "--config") options.config_path = value;
      else {
        try {
          log::set_level(log::parse_level(value));
        } catch (const std::exception& e) {
          std::cerr << options.name << ": " << e.what() << "\n";
          return 64;
        }
      }
      continue;
    }
    std::cerr << options.name << ": unknown or incomplete argument '" << arg << "'\n";
    usage(options.name);
    return 64;
  }
  return -1;
}

int run_service(int argc, char** argv, const std::string& name, const ConfigLoader& load_config,
                const ServiceFactory& make_service) {
  RunnerOptions options;
  options.name = name;
  const log::Level cli_level_before = log::level();
  if (const int rc = parse_arguments(argc, argv, options); rc >= 0) return rc;
  const bool level_from_cli = log::level() != cli_level_before;
  log::set_component(name);

  // Config first: nothing starts on bad config.
  CommonConfig common;
  try {
    config::Node root = options.config_path.empty() ? config::Node::load_string("{}", "<defaults>")
                                                    : config::Node::load_file(options.config_path);
    common.dds.load(root.child("dds"));
    config::Node log_node = root.child("log");
    log_node.read_choice("level", common.log_level, {"debug", "info", "warn", "error", "off"});
    config::Node service_node = root.child("service");
    service_node.read("status_period_s", common.status_period_s, 0.05, 60.0);
    config::Node own = root.child(name);
    load_config(own);
    root.finish();
    common.dds.apply_environment();
  } catch (const config::Error& e) {
    std::cerr << name << ": config error: " << e.what() << "\n";
    return config::kExitConfig;
  }
  if (!level_from_cli) log::set_level(log::parse_level(common.log_level));

  // Signals are taken synchronously by this thread; every thread created from here on inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  SystemClock clock;
  SteadyClock steady;
  const Nanoseconds started = clock.now_ns();
  Counters counters;
  try {
    dds::Participant participant(common.dds, name, &counters);
    dds::Writer<mri_msgs::msg::ServiceStatus> status_writer(participant, dds::topics::diagnostics);
    status_writer.write(make_status(name, clock, started, 0, "starting", counters));
    Context ctx{name, participant, counters, clock};
    std::unique_ptr<Service> service = make_service(ctx);

    uint64_t watchdog_usec = 0;
    const bool watchdog = sd_watchdog_enabled(0, &watchdog_usec) > 0 && watchdog_usec > 0;
    sd_notify(0, "READY=1");
    log::info("running on domain ", common.dds.domain_id, ", namespace ", common.dds.ns,
              watchdog ? ", systemd watchdog on" : "");

    const Nanoseconds status_period = from_seconds(common.status_period_s);
    const Nanoseconds watchdog_period = watchdog ? static_cast<Nanoseconds>(watchdog_usec) * 500 : 0;
    Nanoseconds next_status = steady.now_ns();
    Nanoseconds next_watchdog = steady.now_ns();
    int signal = 0;
    std::optional<int> done;
    while (signal == 0 && !(done = service->finished())) {
      const Nanoseconds now = steady.now_ns();
      if (now >= next_status) {
        const Health h = service->health();
        status_writer.write(make_status(name, clock, started, h.state, h.message, counters));
        next_status = now + status_period;
      }
      if (watchdog && now >= next_watchdog) {
        if (service->alive()) sd_notify(0, "WATCHDOG=1");
        else log::error("service loop is stuck; withholding the watchdog ping");
        next_watchdog = now + watchdog_period;
      }
      Nanoseconds wait = next_status - steady.now_ns();
      if (watchdog) wait = std::min(wait, next_watchdog - steady.now_ns());
      wait = std::clamp<Nanoseconds>(wait, 1000000, 100000000);  // finished() is polled every 0.1 s at most
      timespec timeout{static_cast<time_t>(wait / 1000000000), static_cast<long>(wait % 1000000000)};
      const int got = sigtimedwait(&signals, nullptr, &timeout);
      if (got > 0) signal = got;
    }
    if (done) log::info("task finished with status ", *done, "; stopping");
    else log::info("stopping on ", strsignal(signal));
    sd_notify(0, "STOPPING=1");
    service.reset();
    status_writer.write(make_status(name, clock, started, 3, "stopped", counters));
    // The last word of a clean stop reaches the readers before the participant goes.
    status_writer.wait_for_acknowledgments(std::chrono::milliseconds(500));
    if (done) return *done;
  } catch (const config::Error& e) {
    std::cerr << name << ": config error: " << e.what() << "\n";
    return config::kExitConfig;
  } catch (const std::exception& e) {
    log::error("fatal: ", e.what());
    return 1;
  }
  return 0;
}

}  // namespace mri::service
