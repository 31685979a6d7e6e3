// A minimal service built on the runner, for tests of the runner, the launcher and the diagnostics.
// Config section `probe`:
//   stall_after_s: 0      > 0: its loop stops reporting alive after this long (the watchdog must notice)
//   crash_after_s: 0      > 0: aborts after this long
//   required_key_max: 10  a bounded value, to test range errors
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <thread>

#include "dds/reader.hpp"
#include "service/runner.hpp"

namespace {
struct ProbeConfig {
  double stall_after_s = 0;
  double crash_after_s = 0;
  int required_key_max = 10;
  void load(mri::config::Node node) {
    node.read("stall_after_s", stall_after_s, 0.0, 3600.0);
    node.read("crash_after_s", crash_after_s, 0.0, 3600.0);
    node.read("required_key_max", required_key_max, 0, 10);
  }
};

class Probe final : public mri::service::Service {
 public:
  Probe(const ProbeConfig& config, mri::service::Context& ctx)
      : config_(config),
        setpoints_(ctx.participant, mri::dds::topics::control_setpoint,
                   [](const mri_msgs::msg::Setpoint&, const auto&) {}),
        start_(std::chrono::steady_clock::now()) {
    if (config_.crash_after_s > 0) {
      crasher_ = std::thread([this] {
        std::this_thread::sleep_for(std::chrono::duration<double>(config_.crash_after_s));
        std::abort();
      });
      crasher_.detach();
    }
  }
  bool alive() const override {
    return config_.stall_after_s <= 0 ||
           std::chrono::steady_clock::now() - start_ < std::chrono::duration<double>(config_.stall_after_s);
  }
  mri::service::Health health() const override { return {1, "probing"}; }

 private:
  ProbeConfig config_;
  mri::dds::Reader<mri_msgs::msg::Setpoint> setpoints_;
  std::chrono::steady_clock::time_point start_;
  std::thread crasher_;
};
}  // namespace

int main(int argc, char** argv) { return mri::service::run<ProbeConfig, Probe>(argc, argv, "probe"); }
