// One goal of a benchmark, judged against what the same run measured. Printed as a line that
// tests/bench/run gathers into its summary table:
//   GOAL | <benchmark> | <what> | <measured> | <goal> | <baseline, same run> | met / NOT met
#pragma once

#include <cstdio>
#include <string>

namespace mri::bench {

inline std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

inline bool goal(const char* benchmark, const std::string& what, const std::string& measured, const std::string& target,
                 const std::string& baseline, bool met) {
  std::printf("GOAL | %s | %s | %s | %s | %s | %s\n", benchmark, what.c_str(), measured.c_str(), target.c_str(),
              baseline.c_str(), met ? "met" : "NOT met");
  std::fflush(stdout);
  return met;
}

}  // namespace mri::bench
