// The supervisor of `mri launch`: starts, watches, restarts and stops the processes of a launch file.
#include "launcher.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/signalfd.h>
#include <dirent.h>
#include <sys/stat.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "proc_sample.hpp"

namespace mri::tools {

namespace {
using Clock = std::chrono::steady_clock;

std::string self_dir() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  std::string path(buf, static_cast<std::size_t>(n));
  return path.substr(0, path.find_last_of('/'));
}

void say(const std::string& text) {
  std::fprintf(stdout, "[launch] %s\n", text.c_str());
  std::fflush(stdout);
}

struct Running {
  const ProcessSpec* spec = nullptr;
  pid_t pid = -1;
  int out_fd = -1;
  std::string partial;
  unsigned restarts = 0;
  bool ready = false;
  Clock::time_point last_ping{};
  Clock::time_point restart_at{};
  bool pending_restart = false;
  bool finished = false;  // ended and will not be restarted
  bool failed = false;
  // Resource figures: CPU of the runs that ended plus the current run's last sample.
  double cpu_done_s = 0, cpu_now_s = 0, wall_done_s = 0, max_rss_mib = 0;
  Clock::time_point started_at{};
  int last_status = 0;
  bool fault_sent = false;  // the next death is an injected fault
  std::vector<Outage> outages;
  std::vector<std::pair<double, double>> rss_series;
};

}  // namespace

namespace {

long long wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

namespace {

class Launch {
 public:
  Launch(const LaunchSpec& spec, bool handle_signals, const std::atomic<bool>* stop)
      : spec_(spec), handle_signals_(handle_signals), stop_(stop), bin_dir_(self_dir()) {
    if (!spec.log_path.empty()) {
      log_ = std::fopen(spec.log_path.c_str(), "a");
      if (!log_) note("cannot open the log " + spec.log_path + ": " + std::strerror(errno));
    }
  }
  ~Launch() {
    if (log_) std::fclose(log_);
  }

  std::vector<ProcessStats> stats() const {
    std::vector<ProcessStats> out;
    for (const auto& r : procs_)
      out.push_back({r.spec->name, r.outages, r.rss_series, r.restarts, r.cpu_done_s + r.cpu_now_s, r.wall_done_s, r.max_rss_mib, r.last_status});
    return out;
  }

  int run() {
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGCHLD);
    if (handle_signals_) {
      sigaddset(&mask, SIGINT);
      sigaddset(&mask, SIGTERM);
    }
    sigset_t old_mask;
    pthread_sigmask(SIG_BLOCK, &mask, &old_mask);
    old_mask_ = old_mask;
    signal_fd_ = signalfd(-1, &mask, SFD_CLOEXEC | SFD_NONBLOCK);
    open_notify_socket();

    for (const auto& p : spec_.processes) {
      Running r;
      r.spec = &p;
      procs_.push_back(r);
    }
    if (const int n = clean_stale_shm(); n > 0) note("removed " + std::to_string(n) + " stale shared-memory files from /dev/shm");
    for (auto& r : procs_) start(r);
    const auto t0 = Clock::now();
    std::vector<bool> fault_done(spec_.faults.size(), false);

    while (true) {
      if (stop_ && stop_->load() && !stopping_) begin_stop("stop requested");
      for (std::size_t i = 0; i < spec_.faults.size() && !stopping_; ++i) {
        const FaultSpec& f = spec_.faults[i];
        if (fault_done[i] || Clock::now() - t0 < std::chrono::duration<double>(f.at_s)) continue;
        fault_done[i] = true;
        for (auto& r : procs_) {
          if (r.spec->name != f.process) continue;
          if (r.pid <= 0) {
            note("fault at " + std::to_string(f.at_s) + " s: " + f.process + " is not running");
            continue;
          }
          note("fault at " + std::to_string(f.at_s) + " s: " + strsignal(f.signal) + " to " + f.process);
          r.fault_sent = true;
          r.outages.push_back({wall_ns(), 0, true});
          ::kill(r.pid, f.signal);
        }
      }
      if (all_done()) break;
      if (stopping_ && Clock::now() >= kill_at_) kill_remaining();
      poll_once();
      reap();  // also without SIGCHLD: a thread of the caller may have taken it
      check_restarts_and_watchdogs();
      if (Clock::now() >= next_sample_) {
        const bool keep = ++samples_ % 10 == 0;  // every 5 s into the series
        for (auto& r : procs_) sample(r, keep ? std::optional<double>(std::chrono::duration<double>(Clock::now() - t0).count()) : std::nullopt);
        next_sample_ = Clock::now() + std::chrono::milliseconds(500);
      }
    }
    for (auto& r : procs_) drain(r, true);
    // A killed writer's data-sharing segment outlives it for as long as its readers map it; once
    // they have all ended, nobody would remove it.
    if (const int n = clean_stale_shm(); n > 0) note("removed " + std::to_string(n) + " stale shared-memory files from /dev/shm");
    ::close(signal_fd_);
    if (notify_fd_ >= 0) {
      ::close(notify_fd_);
      ::unlink(notify_path_.c_str());
    }
    pthread_sigmask(SIG_SETMASK, &old_mask_, nullptr);
    return required_failed_ ? 1 : 0;
  }

 private:
  void open_notify_socket() {
    notify_path_ = "/tmp/mri-launch-" + std::to_string(::getpid()) + ".notify";
    ::unlink(notify_path_.c_str());
    notify_fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, notify_path_.c_str(), sizeof addr.sun_path - 1);
    int one = 1;
    if (notify_fd_ < 0 || ::bind(notify_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
        ::setsockopt(notify_fd_, SOL_SOCKET, SO_PASSCRED, &one, sizeof one) != 0) {
      note("cannot open the notification socket (" + std::string(std::strerror(errno)) + "); READY/WATCHDOG ignored");
      if (notify_fd_ >= 0) ::close(notify_fd_);
      notify_fd_ = -1;
    }
  }

  void start(Running& r) {
    if (r.out_fd >= 0) {  // what the previous run left in its pipe
      drain(r, true);
      ::close(r.out_fd);
      r.out_fd = -1;
    }
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) {
      note(r.spec->name + ": pipe failed: " + std::strerror(errno));
      mark_failed(r);
      return;
    }
    std::vector<std::string> argv = r.spec->command;
    if (argv[0].find('/') == std::string::npos) {
      const std::string beside = bin_dir_ + "/" + argv[0];
      if (::access(beside.c_str(), X_OK) == 0) argv[0] = beside;
    }
    std::vector<std::string> env = r.spec->env;
    if (notify_fd_ >= 0) env.push_back("NOTIFY_SOCKET=" + notify_path_);
    if (r.spec->watchdog_s > 0)
      env.push_back("WATCHDOG_USEC=" + std::to_string(static_cast<long long>(r.spec->watchdog_s * 1e6)));
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::setpgid(0, 0);
      // A launcher that dies (SIGKILL, a crash) takes its processes with it: left running, they would
      // go on publishing into whatever starts next on their domain. The signal is sent when the
      // forking thread ends, and every start runs on the launcher's one loop thread.
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(1);  // it died before the line above took effect
      pthread_sigmask(SIG_SETMASK, &old_mask_, nullptr);
      ::signal(SIGINT, SIG_DFL);
      ::signal(SIGTERM, SIG_DFL);
      ::dup2(fds[1], STDOUT_FILENO);
      ::dup2(fds[1], STDERR_FILENO);
      ::unsetenv("NOTIFY_SOCKET");
      ::unsetenv("WATCHDOG_USEC");
      ::unsetenv("WATCHDOG_PID");
      for (const auto& e : env) ::putenv(const_cast<char*>(e.c_str()));
      // As the systemd units' Nice=: raising priority needs CAP_SYS_NICE; without it, it stays as is.
      if (r.spec->nice != 0 && ::setpriority(PRIO_PROCESS, 0, r.spec->nice) != 0 && r.spec->nice > 0)
        std::fprintf(stderr, "cannot set nice %d: %s\n", r.spec->nice, std::strerror(errno));
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      std::fprintf(stderr, "cannot execute %s: %s\n", args[0], std::strerror(errno));
      ::_exit(127);
    }
    ::close(fds[1]);
    if (pid < 0) {
      ::close(fds[0]);
      note(r.spec->name + ": fork failed: " + std::strerror(errno));
      mark_failed(r);
      return;
    }
    r.pid = pid;
    r.started_at = Clock::now();
    r.cpu_done_s += r.cpu_now_s;
    r.cpu_now_s = 0;
    r.out_fd = fds[0];
    ::fcntl(r.out_fd, F_SETFL, O_NONBLOCK);
    r.ready = false;
    r.pending_restart = false;
    r.last_ping = Clock::now();
    note(r.spec->name + " started (pid " + std::to_string(pid) + ")");
  }

  void line(const Running& r, const std::string& text) {
    if (r.spec->console) std::fprintf(stdout, "[%s] %s\n", r.spec->name.c_str(), text.c_str());
    if (log_) {
      std::fprintf(log_, "[%s] %s\n", r.spec->name.c_str(), text.c_str());
      std::fflush(log_);
    }
  }
  void note(const std::string& text) {
    say(text);
    if (log_) {
      std::fprintf(log_, "[launch] %s\n", text.c_str());
      std::fflush(log_);
    }
  }

  void sample(Running& r, std::optional<double> series_t) {
    if (r.pid <= 0) return;
    double cpu = 0, rss = 0;
    if (!sample_process(r.pid, cpu, rss)) return;
    r.cpu_now_s = cpu;
    r.max_rss_mib = std::max(r.max_rss_mib, rss);
    if (series_t) r.rss_series.emplace_back(*series_t, rss);
  }

  void mark_failed(Running& r) {
    r.finished = true;
    r.failed = true;
    if (r.spec->required && !stopping_) {
      required_failed_ = true;
      begin_stop("required process " + r.spec->name + " failed");
    }
  }

  void begin_stop(const std::string& why) {
    if (stopping_) return;
    stopping_ = true;
    note("stopping (" + why + ")");
    kill_at_ = Clock::now() + std::chrono::milliseconds(static_cast<long>(spec_.stop_timeout_s * 1000));
    for (auto& r : procs_) {
      r.pending_restart = false;
      if (r.pid > 0) ::kill(r.pid, SIGTERM);
      else r.finished = true;
    }
  }

  // The threads' stacks of a process that hangs, into the log (gdb, when installed): where it hung is
  // what its last log line cannot say.
  void log_stacks(const Running& r) {
    if (!log_ || std::system("command -v gdb > /dev/null 2>&1") != 0) return;
    const std::string cmd = "timeout 20 gdb -batch -nx -p " + std::to_string(r.pid) +
                            " -ex 'thread apply all bt' 2>&1 | grep -E '^(Thread|#)'";
    FILE* in = ::popen(cmd.c_str(), "r");
    if (!in) return;
    std::fprintf(log_, "[launch] %s's threads before SIGKILL:\n", r.spec->name.c_str());
    char line[1024];
    int lines = 0;
    while (std::fgets(line, sizeof line, in) && lines++ < 400) std::fprintf(log_, "[launch]   %s", line);
    ::pclose(in);
    std::fflush(log_);
  }

  void kill_remaining() {
    for (auto& r : procs_) {
      if (r.pid > 0) {
        note(r.spec->name + " did not stop in " + std::to_string(spec_.stop_timeout_s) + " s: SIGKILL");
        log_stacks(r);
        ::kill(-r.pid, SIGKILL);
        ::kill(r.pid, SIGKILL);
      }
    }
    kill_at_ = Clock::now() + std::chrono::hours(1);
  }

  bool all_done() const {
    for (const auto& r : procs_)
      if (!r.finished) return false;
    return true;
  }

  void poll_once() {
    std::vector<pollfd> fds;
    fds.push_back({signal_fd_, POLLIN, 0});
    if (notify_fd_ >= 0) fds.push_back({notify_fd_, POLLIN, 0});
    std::vector<Running*> owners;
    for (auto& r : procs_) {
      if (r.out_fd >= 0) {
        fds.push_back({r.out_fd, POLLIN, 0});
        owners.push_back(&r);
      }
    }
    ::poll(fds.data(), fds.size(), 50);
    const std::size_t first_out = notify_fd_ >= 0 ? 2 : 1;
    for (std::size_t i = first_out; i < fds.size(); ++i)
      if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) drain(*owners[i - first_out], false);
    if (notify_fd_ >= 0 && (fds[1].revents & POLLIN)) read_notifications();
    if (fds[0].revents & POLLIN) read_signals();
  }

  void drain(Running& r, bool final) {
    if (r.out_fd < 0) return;
    char buf[4096];
    while (true) {
      const ssize_t n = ::read(r.out_fd, buf, sizeof buf);
      if (n > 0) {
        r.partial.append(buf, static_cast<std::size_t>(n));
        std::size_t pos;
        while ((pos = r.partial.find('\n')) != std::string::npos) {
          line(r, r.partial.substr(0, pos));
          r.partial.erase(0, pos + 1);
        }
        continue;
      }
      if (n == 0 || final) {
        if (!r.partial.empty()) line(r, r.partial);
        r.partial.clear();
        if (n == 0) {
          ::close(r.out_fd);
          r.out_fd = -1;
        }
      }
      break;
    }
    std::fflush(stdout);
  }

  void read_notifications() {
    while (true) {
      char buf[1024];
      char control[CMSG_SPACE(sizeof(ucred))];
      iovec iov{buf, sizeof buf - 1};
      msghdr msg{};
      msg.msg_iov = &iov;
      msg.msg_iovlen = 1;
      msg.msg_control = control;
      msg.msg_controllen = sizeof control;
      const ssize_t n = ::recvmsg(notify_fd_, &msg, MSG_DONTWAIT);
      if (n <= 0) return;
      buf[n] = '\0';
      pid_t sender = -1;
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c))
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_CREDENTIALS)
          sender = reinterpret_cast<ucred*>(CMSG_DATA(c))->pid;
      for (auto& r : procs_) {
        if (r.pid != sender || sender <= 0) continue;
        const std::string text(buf);
        if (text.find("READY=1") != std::string::npos && !r.ready) {
          r.ready = true;
          r.last_ping = Clock::now();
          if (!r.outages.empty() && r.outages.back().up_ns == 0) {
            r.outages.back().up_ns = wall_ns();
            note(r.spec->name + " ready again " + std::to_string((r.outages.back().up_ns - r.outages.back().down_ns) / 1000000) +
                 " ms after it went down");
          } else {
            note(r.spec->name + " ready");
          }
        }
        if (text.find("WATCHDOG=1") != std::string::npos) r.last_ping = Clock::now();
      }
    }
  }

  void read_signals() {
    signalfd_siginfo info;
    while (::read(signal_fd_, &info, sizeof info) == sizeof info) {
      if (info.ssi_signo == SIGCHLD) reap();
      else begin_stop(std::string("received ") + strsignal(static_cast<int>(info.ssi_signo)));
    }
  }

  void reap() {
    int status = 0;
    pid_t pid;
    while ((pid = ::waitpid(-1, &status, WNOHANG)) > 0) {
      for (auto& r : procs_) {
        if (r.pid != pid) continue;
        drain(r, false);
        r.pid = -1;
        r.wall_done_s += std::chrono::duration<double>(Clock::now() - r.started_at).count();
        r.last_status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
        const std::string how = WIFEXITED(status) ? "exited with status " + std::to_string(WEXITSTATUS(status))
                                                  : std::string("killed by ") + strsignal(WTERMSIG(status));
        note(r.spec->name + " " + how);
        // A process killed by a signal leaves its shared-memory transport files behind.
        if (WIFSIGNALED(status)) {
          if (const int n = clean_stale_shm(); n > 0) note("removed " + std::to_string(n) + " stale shared-memory files from /dev/shm");
        }
        if (stopping_) {
          r.finished = true;
          continue;
        }
        if (!r.fault_sent && !clean) r.outages.push_back({wall_ns(), 0, false});  // a fault sent it opened one already
        r.fault_sent = false;
        const bool wants = r.spec->restart == RestartPolicy::always ||
                           (r.spec->restart == RestartPolicy::on_failure && !clean);
        if (wants && r.restarts < r.spec->max_restarts) {
          ++r.restarts;
          r.pending_restart = true;
          r.restart_at = Clock::now() + std::chrono::milliseconds(static_cast<long>(r.spec->restart_delay_s * 1000));
          note(r.spec->name + " restarts in " + std::to_string(r.spec->restart_delay_s) + " s (restart " +
              std::to_string(r.restarts) + " of " + std::to_string(r.spec->max_restarts) + ")");
        } else if (!clean) {
          if (wants) note(r.spec->name + " used all " + std::to_string(r.spec->max_restarts) + " restarts");
          mark_failed(r);
        } else {
          r.finished = true;
          if (r.spec->required) begin_stop("required process " + r.spec->name + " ended");
        }
      }
    }
  }

  void check_restarts_and_watchdogs() {
    const auto now = Clock::now();
    for (auto& r : procs_) {
      if (r.pending_restart && !stopping_ && now >= r.restart_at) start(r);
      if (r.pid > 0 && r.ready && r.spec->watchdog_s > 0 && !stopping_ &&
          now - r.last_ping > std::chrono::duration<double>(r.spec->watchdog_s)) {
        note(r.spec->name + " missed its watchdog (" + std::to_string(r.spec->watchdog_s) + " s): SIGABRT");
        ::kill(r.pid, SIGABRT);
        r.ready = false;
      }
    }
  }

  const LaunchSpec& spec_;
  bool handle_signals_;
  const std::atomic<bool>* stop_;
  std::string bin_dir_;
  std::vector<Running> procs_;
  int signal_fd_ = -1;
  int notify_fd_ = -1;
  std::string notify_path_;
  sigset_t old_mask_{};
  bool stopping_ = false;
  bool required_failed_ = false;
  Clock::time_point kill_at_ = Clock::now() + std::chrono::hours(24 * 365);
  Clock::time_point next_sample_ = Clock::now();
  unsigned long samples_ = 0;
  std::FILE* log_ = nullptr;
};

}  // namespace

int run_launch(const LaunchSpec& spec, bool handle_signals, const std::atomic<bool>* stop, std::vector<ProcessStats>* stats) {
  Launch launch(spec, handle_signals, stop);
  const int rc = launch.run();
  if (stats) *stats = launch.stats();
  return rc;
}

int launch_command(int argc, char** argv) {
  if (argc < 1) {
    std::cerr << "usage: mri launch <launch.yaml> [--compose]\n";
    return 64;
  }
  if (argc >= 2 && std::string(argv[1]) == "--compose") {
    try {
      std::cout << compose_file(load_launch_file(argv[0], false), argv[0]);
      return 0;
    } catch (const config::Error& e) {
      std::cerr << "mri launch: " << e.what() << "\n";
      return config::kExitConfig;
    }
  }
  LaunchSpec spec;
  try {
    spec = load_launch_file(argv[0]);
  } catch (const config::Error& e) {
    std::cerr << "mri launch: " << e.what() << "\n";
    return config::kExitConfig;
  }
  return run_launch(spec);
}

}  // namespace mri::tools
