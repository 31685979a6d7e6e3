// Child processes for tests: spawn with captured output, signal, wait.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <atomic>
#include <map>
#include <string>
#include <vector>

namespace mri::test {

class Process {
 public:
  // Starts argv with extra environment entries; stdout and stderr are captured together.
  explicit Process(std::vector<std::string> argv, std::map<std::string, std::string> env = {});
  ~Process();  // SIGKILLs and reaps when still running
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  void signal(int sig);
  // Waits for the exit; returns the exit status, 128+signal when killed, -1 on timeout.
  int wait(std::chrono::milliseconds timeout = std::chrono::seconds(30));
  bool running();
  // Everything printed so far.
  std::string output();
  // Waits until the output contains text; false on timeout.
  bool wait_for_output(const std::string& text, std::chrono::milliseconds timeout);

 private:
  void read_available();
  pid_t pid_ = -1;
  int fd_ = -1;
  int status_ = -1;
  bool reaped_ = false;
  std::string output_;
};

// Directory of the test binaries and tools (bin/ of the build tree).
std::string bin_dir();
// A DDS domain and namespace of their own for the running test, so tests may run in parallel.
int test_domain();
std::string test_namespace();
// Environment that points a child at test_domain() / test_namespace().
std::map<std::string, std::string> test_env();
// How long a test waits for a process to start: `normal`, times MRI_TEST_SLOWDOWN when set (a
// sanitizer build starts several times slower; tests/sanitize/run sets it). Only waits scale;
// no pass criterion does.
std::chrono::milliseconds start_wait(std::chrono::milliseconds normal);
// Every thread's stack of a running process (gdb, batch mode), for the log of a test that found it
// stuck; a note when gdb is missing.
std::string thread_stacks(pid_t pid);

}  // namespace mri::test

#include <thread>

#include "dds/dds_config.hpp"

namespace mri::test {

// A DDS config on test_domain() / test_namespace(), for the test's own participants.
inline dds::DdsConfig dds_config() {
  dds::DdsConfig c;
  c.domain_id = test_domain();
  c.ns = test_namespace();
  return c;
}

// Calls fn every period on a thread of its own until stop() or destruction, so that an ASSERT that
// returns early still ends it.
class Repeat {
 public:
  Repeat(std::chrono::milliseconds period, std::function<void()> fn)
      : thread_([this, period, fn = std::move(fn)] {
          while (!stop_.load()) {
            fn();
            std::this_thread::sleep_for(period);
          }
        }) {}
  ~Repeat() { stop(); }
  Repeat(const Repeat&) = delete;
  Repeat& operator=(const Repeat&) = delete;
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// Polls pred every 5 ms until it holds or the timeout passes; returns its last value.
template <class Pred>
bool eventually(Pred pred, std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

}  // namespace mri::test
