// The small runner every service starts through.
//
//   int main(int argc, char** argv) { return mri::service::run<MyConfig, MyService>(argc, argv, "my_service"); }
//
// It reads `--config FILE` (sections `dds`, `log`, `service` and the service's own section, named after
// the service), rejects bad config with one line and exit status 78, creates the DDS participant,
// constructs the service, reports READY and WATCHDOG to systemd when NOTIFY_SOCKET is set, publishes a
// ServiceStatus on `diagnostics` every second, and on SIGINT/SIGTERM destroys the service before the
// participant. Config must provide `void load(config::Node)`; the service a constructor
// `Service(const Config&, Context&)`.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "clock/clock.hpp"
#include "config/config.hpp"
#include "dds/participant.hpp"
#include "mri_msgs/msg/ServiceStatus.h"
#include "util/counters.hpp"

namespace mri::service {

struct Health {
  std::uint8_t state = mri_msgs::msg::ServiceStatus_Constants::STATE_RUNNING;  // ServiceStatus_Constants::STATE_*
  std::string message;  // what is wrong, empty when nothing is
  static Health running(std::string message = {}) { return {mri_msgs::msg::ServiceStatus_Constants::STATE_RUNNING, std::move(message)}; }
  static Health degraded(std::string message) { return {mri_msgs::msg::ServiceStatus_Constants::STATE_DEGRADED, std::move(message)}; }
};

class Service {
 public:
  virtual ~Service() = default;
  // Reported on `diagnostics` every second.
  virtual Health health() const { return {}; }
  // False when an internal loop is stuck: the runner then stops pinging the systemd watchdog.
  virtual bool alive() const { return true; }
  // A service with a task of its own (a scripted run) returns its exit status once the task is over;
  // the runner then stops it as it would on SIGTERM and exits with that status.
  virtual std::optional<int> finished() const { return std::nullopt; }
};

struct Context {
  std::string name;
  dds::Participant& participant;
  Counters& counters;
  const Clock& clock;  // stamps (shared epoch)
};

struct RunnerOptions {
  std::string name;         // service name, also the instance key on `diagnostics`
  std::string config_path;  // empty: built-in defaults
  double status_period_s = 1.0;
};

using ConfigLoader = std::function<void(config::Node& section)>;
using ServiceFactory = std::function<std::unique_ptr<Service>(Context&)>;

// Parses the command line. Returns -1 to continue, or an exit status (help, bad usage).
int parse_arguments(int argc, char** argv, RunnerOptions& options);
// Runs a service. load_config reads the service's own section (exceptions of type config::Error end
// the process with status 78 before anything else starts).
int run_service(int argc, char** argv, const std::string& name, const ConfigLoader& load_config,
                const ServiceFactory& make_service);

template <class Config, class Impl>
int run(int argc, char** argv, const std::string& name) {
  auto config = std::make_shared<Config>();
  return run_service(
      argc, argv, name, [config](config::Node& section) { config->load(section); },
      [config](Context& ctx) -> std::unique_ptr<Service> { return std::make_unique<Impl>(*config, ctx); });
}

}  // namespace mri::service
