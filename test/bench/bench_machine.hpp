// What every benchmark prints about the machine it ran on, and its clock: the CPU model, the load average, and
// the calling thread's CPU time (figures from a shared VM compare within one run only).
#pragma once

#include <time.h>

#include <fstream>
#include <string>

namespace cornfusion::bench {

/// The value of the first /proc/cpuinfo line starting with `key` ("unknown" without one).
inline std::string cpuinfo_field(const char* key) {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) == 0) {
      const auto colon = line.find(':');
      return colon == std::string::npos ? line : line.substr(colon + 2);
    }
  }
  return "unknown";
}

/// The CPU model ("model name").
inline std::string cpu_model() { return cpuinfo_field("model name"); }

/// "1min 5min 15min" from /proc/loadavg.
inline std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

/// CPU time of the calling thread [ms].
inline double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

/// CPU time of the whole process, all threads [ms].
inline double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

}  // namespace cornfusion::bench
