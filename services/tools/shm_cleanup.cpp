// Fast DDS's shared-memory files that killed processes leave behind, found through /proc and removed.
#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "launcher.hpp"

namespace mri::tools {

// Fast DDS's shared-memory files in /dev/shm: data-sharing segments (fast_datasharing_*), transport
// segments and ports (fastrtps_*, with their _el lock files and sem.*_mutex semaphores). A process
// killed by a signal leaves its own behind, and `fastdds shm clean` takes only some: a port whose
// listeners all died, with its semaphore possibly still held, blocks every later participant of
// that domain. Files are grouped by the segment they belong to; a group that no live process maps,
// and that is not brand new, is stale and is removed. Returns how many files went.
int clean_stale_shm(const std::string& dir) {
  std::set<std::string> mapped;
  if (DIR* proc = ::opendir("/proc")) {
    while (dirent* e = ::readdir(proc)) {
      if (e->d_name[0] < '0' || e->d_name[0] > '9') continue;
      std::ifstream maps(std::string("/proc/") + e->d_name + "/maps");
      std::string line;
      while (std::getline(maps, line)) {
        const auto at = line.find(dir + "/");
        if (at != std::string::npos) mapped.insert(line.substr(at + dir.size() + 1));
      }
    }
    ::closedir(proc);
  }
  auto group_of = [](std::string name) {
    if (name.rfind("sem.", 0) == 0) name = name.substr(4);
    for (const char* suffix : {"_mutex", "_el"})
      if (name.size() > std::strlen(suffix) && name.compare(name.size() - std::strlen(suffix), std::string::npos, suffix) == 0)
        name.resize(name.size() - std::strlen(suffix));
    return name;
  };
  struct Group {
    std::vector<std::string> files;
    bool in_use = false;
    bool young = false;
  };
  std::map<std::string, Group> groups;
  const auto now = std::chrono::system_clock::now();
  if (DIR* shm = ::opendir(dir.c_str())) {
    while (dirent* e = ::readdir(shm)) {
      const std::string name = e->d_name;
      if (name.rfind("fast_datasharing_", 0) != 0 && name.rfind("fastrtps_", 0) != 0 && name.rfind("sem.fastrtps_", 0) != 0) continue;
      Group& g = groups[group_of(name)];
      g.files.push_back(name);
      g.in_use = g.in_use || mapped.count(name) > 0;
      struct stat st {};
      if (::stat((dir + "/" + name).c_str(), &st) == 0 && now - std::chrono::system_clock::from_time_t(st.st_mtime) < std::chrono::seconds(5))
        g.young = true;  // being set up
    }
    ::closedir(shm);
  }
  int removed = 0;
  for (const auto& [base, g] : groups) {
    if (g.in_use || g.young) continue;
    for (const auto& f : g.files) removed += ::unlink((dir + "/" + f).c_str()) == 0;
  }
  return removed;
}

}  // namespace mri::tools
