#include "process.hpp"

#include <cstdio>
#include <cstdlib>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <climits>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <thread>

namespace mri::test {

Process::Process(std::vector<std::string> argv, std::map<std::string, std::string> env) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  pid_ = ::fork();
  if (pid_ == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::dup2(fds[1], STDERR_FILENO);
    sigset_t none;
    sigemptyset(&none);
    pthread_sigmask(SIG_SETMASK, &none, nullptr);
    for (const auto& [k, v] : env) ::setenv(k.c_str(), v.c_str(), 1);
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    std::fprintf(stderr, "exec %s failed: %s\n", args[0], std::strerror(errno));
    ::_exit(127);
  }
  ::close(fds[1]);
  fd_ = fds[0];
  ::fcntl(fd_, F_SETFL, O_NONBLOCK);
}

Process::~Process() {
  if (!reaped_ && pid_ > 0) {
    ::kill(pid_, SIGKILL);
    wait(std::chrono::seconds(10));
  }
  if (fd_ >= 0) ::close(fd_);
}

void Process::signal(int sig) {
  if (!reaped_ && pid_ > 0) ::kill(pid_, sig);
}

void Process::read_available() {
  char buf[4096];
  ssize_t n;
  while (fd_ >= 0 && (n = ::read(fd_, buf, sizeof buf)) > 0) output_.append(buf, static_cast<std::size_t>(n));
}

bool Process::running() {
  if (reaped_) return false;
  int st = 0;
  if (::waitpid(pid_, &st, WNOHANG) == pid_) {
    reaped_ = true;
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    return false;
  }
  return true;
}

int Process::wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (running()) {
    read_available();
    if (std::chrono::steady_clock::now() > deadline) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  read_available();
  return status_;
}

std::string Process::output() {
  read_available();
  return output_;
}

bool Process::wait_for_output(const std::string& text, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (output().find(text) != std::string::npos) return true;
    pollfd p{fd_, POLLIN, 0};
    ::poll(&p, 1, 20);
  }
  return output().find(text) != std::string::npos;
}

std::string bin_dir() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  std::string path(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
  return path.substr(0, path.find_last_of('/'));
}

namespace {
std::size_t test_hash() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "none";
  return std::hash<std::string>{}(name);
}
}  // namespace

int test_domain() { return 1 + static_cast<int>(test_hash() % 200); }

std::string test_namespace() { return "/t" + std::to_string(::getpid()) + "_" + std::to_string(test_hash() % 100000); }

std::map<std::string, std::string> test_env() {
  return {{"MRI_DOMAIN_ID", std::to_string(test_domain())}, {"MRI_NAMESPACE", test_namespace()}};
}

std::string thread_stacks(pid_t pid) {
  const std::string cmd = "gdb -p " + std::to_string(pid) + " -batch -ex 'thread apply all bt 30' 2>/dev/null";
  std::string out;
  if (FILE* f = ::popen(cmd.c_str(), "r")) {
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, n);
    ::pclose(f);
  }
  return out.empty() ? "(no stacks: gdb is missing or could not attach)" : out;
}

std::chrono::milliseconds start_wait(std::chrono::milliseconds normal) {
  const char* v = std::getenv("MRI_TEST_SLOWDOWN");
  const double k = v ? std::atof(v) : 1.0;
  return k > 1.0 ? std::chrono::milliseconds(static_cast<long long>(normal.count() * k)) : normal;
}

}  // namespace mri::test
