// Stale Fast DDS shared-memory segments (shm_cleanup.hpp).
#include "cornfusion/runtime/shm_cleanup.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <ctime>
#include <vector>

namespace cornfusion::runtime {
namespace {

/// Whether `name` is "fastrtps_" + 16 hex digits + "_el" (a segment's lock file, not a port's).
bool is_segment_lock(const std::string& name) {
  static const std::string kPrefix = "fastrtps_", kSuffix = "_el";
  if (name.size() != kPrefix.size() + 16 + kSuffix.size() || name.compare(0, kPrefix.size(), kPrefix) != 0 ||
      name.compare(name.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0)
    return false;
  for (std::size_t i = kPrefix.size(); i < kPrefix.size() + 16; ++i)
    if (std::isxdigit(static_cast<unsigned char>(name[i])) == 0) return false;
  return true;
}

}  // namespace

StaleShmSegments remove_stale_shm_segments(const std::string& dir, double min_age_s) {
  StaleShmSegments out;
  std::vector<std::string> locks;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (const dirent* e = ::readdir(d)) {
      const std::string name = e->d_name;
      if (is_segment_lock(name)) locks.push_back(name);
    }
    ::closedir(d);
  }
  const std::time_t now = std::time(nullptr);
  for (const std::string& lock_name : locks) {
    const std::string lock_path = dir + "/" + lock_name;
    const std::string segment_path = lock_path.substr(0, lock_path.size() - 3);
    struct stat lock_stat {};
    if (::stat(lock_path.c_str(), &lock_stat) != 0) continue;
    if (static_cast<double>(now - lock_stat.st_mtime) <= min_age_s) continue;
    const int fd = ::open(lock_path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) continue;
    // Held by its owner while the owner lives; ours now (until close) if the owner is gone.
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      struct stat segment_stat {};
      const bool has_segment = ::stat(segment_path.c_str(), &segment_stat) == 0;
      if ((!has_segment || ::unlink(segment_path.c_str()) == 0) && ::unlink(lock_path.c_str()) == 0 && has_segment) {
        ++out.removed;
        out.bytes += static_cast<std::size_t>(segment_stat.st_size);
      }
    }
    ::close(fd);
  }
  return out;
}

}  // namespace cornfusion::runtime
