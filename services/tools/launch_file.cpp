// The launch file: processes, restart policies, faults, with ${VAR} expanded from the environment.
#include <signal.h>

#include <algorithm>
#include <cstdlib>
#include <set>
#include <string>

#include "launcher.hpp"

namespace mri::tools {

FaultSpec parse_fault(config::Node f) {
  FaultSpec fault;
  f.read("at_s", fault.at_s, 0.0, 86400.0);
  f.read("kill", fault.process);
  std::string sig = "KILL";
  f.read_choice("signal", sig, {"KILL", "TERM", "ABRT", "SEGV"});
  fault.signal = sig == "KILL" ? SIGKILL : sig == "TERM" ? SIGTERM : sig == "ABRT" ? SIGABRT : SIGSEGV;
  f.finish();
  return fault;
}

std::string expand_variables(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '$' && i + 1 < text.size() && text[i + 1] == '{') {
      const auto end = text.find('}', i + 2);
      if (end == std::string::npos) throw config::Error("unterminated ${ in '" + text + "'");
      std::string name = text.substr(i + 2, end - i - 2);
      std::string fallback;
      bool has_fallback = false;
      if (const auto sep = name.find(":-"); sep != std::string::npos) {
        fallback = name.substr(sep + 2);
        name = name.substr(0, sep);
        has_fallback = true;
      }
      const char* v = std::getenv(name.c_str());
      if (v && *v) out += v;
      else if (has_fallback) out += fallback;
      else throw config::Error("environment variable " + name + " is not set (in '" + text + "')");
      i = end;
    } else {
      out += text[i];
    }
  }
  return out;
}

LaunchSpec parse_launch(config::Node root, bool expand) {
  LaunchSpec spec;
  spec.origin = root.origin();
  root.read("stop_timeout_s", spec.stop_timeout_s, 0.1, 600.0);
  for (config::Node p : root.children("processes")) {
    ProcessSpec s;
    p.read("name", s.name);
    if (s.name.empty()) p.fail("name", "must be given");
    p.read("command", s.command);
    if (s.command.empty()) p.fail("command", "must be a non-empty list of arguments");
    std::string restart = "never";
    p.read_choice("restart", restart, {"never", "on-failure", "always"});
    s.restart = restart == "never" ? RestartPolicy::never
                : restart == "always" ? RestartPolicy::always
                                      : RestartPolicy::on_failure;
    p.read("restart_delay_s", s.restart_delay_s, 0.0, 60.0);
    p.read("max_restarts", s.max_restarts, 0u, 1000000u);
    p.read("required", s.required);
    p.read("watchdog_s", s.watchdog_s, 0.0, 600.0);
    p.read("console", s.console);
    p.read("nice", s.nice, -20, 19);
    p.read("publish", s.publish);
    p.read("env", s.env);
    try {
      for (auto& a : s.command) a = expand ? expand_variables(a) : a;
      for (auto& e : s.env) {
        if (expand) e = expand_variables(e);
        if (e.find('=') == std::string::npos) p.fail("env", "entries must be KEY=value, got '" + e + "'");
      }
    } catch (const config::Error& e) {
      p.fail("command", e.what());
    }
    for (const auto& other : spec.processes)
      if (other.name == s.name) p.fail("name", "'" + s.name + "' is used twice");
    spec.processes.push_back(s);
  }
  if (spec.processes.empty()) root.fail("processes", "must list at least one process");
  for (config::Node f : root.children("faults")) {
    const FaultSpec fault = parse_fault(f);
    const bool known = std::any_of(spec.processes.begin(), spec.processes.end(), [&](const ProcessSpec& p) { return p.name == fault.process; });
    if (!known) f.fail("kill", "'" + fault.process + "' is not one of the processes");
    spec.faults.push_back(fault);
  }
  root.finish();
  return spec;
}

LaunchSpec load_launch_file(const std::string& path, bool expand) { return parse_launch(config::Node::load_file(path), expand); }

}  // namespace mri::tools
