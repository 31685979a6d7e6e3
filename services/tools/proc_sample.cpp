#include "proc_sample.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstring>

namespace mri::tools {

bool sample_process(pid_t pid, double& cpu_s, double& rss_mib) {
  char path[64];
  std::snprintf(path, sizeof path, "/proc/%d/stat", static_cast<int>(pid));
  FILE* f = std::fopen(path, "r");
  if (!f) return false;
  char buf[2048];
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  buf[n] = '\0';
  const char* after = std::strrchr(buf, ')');  // the command name may hold spaces
  if (!after) return false;
  unsigned long utime = 0, stime = 0;
  long rss_pages = 0;
  // Fields after the name: state(3) ... utime(14) stime(15) ... rss(24).
  if (std::sscanf(after + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu %*d %*d %*d %*d %*d %*d %*u %*u %ld", &utime, &stime,
                  &rss_pages) != 3)
    return false;
  const double tick = static_cast<double>(::sysconf(_SC_CLK_TCK));
  cpu_s = static_cast<double>(utime + stime) / tick;
  rss_mib = static_cast<double>(rss_pages) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
  return true;
}

}  // namespace mri::tools
