// What a live process costs, read from /proc: the supervisor's CPU and memory figures per process.
#pragma once

#include <sys/types.h>

namespace mri::tools {

// utime + stime (s) and resident memory (MiB) of a live process; false when it cannot be read (it
// has ended, or is not ours to read).
bool sample_process(pid_t pid, double& cpu_s, double& rss_mib);

}  // namespace mri::tools
