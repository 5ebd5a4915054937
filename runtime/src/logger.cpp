#include "cornfusion/runtime/logger.hpp"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <mutex>

namespace cornfusion::runtime {
namespace {

LogLevel initial_threshold() {
  const char* env = std::getenv("CORNFUSION_LOG_LEVEL");
  if (!env) return LogLevel::kInfo;
  if (!std::strcmp(env, "debug")) return LogLevel::kDebug;
  if (!std::strcmp(env, "warn")) return LogLevel::kWarn;
  if (!std::strcmp(env, "error")) return LogLevel::kError;
  return LogLevel::kInfo;
}

std::atomic<int>& threshold_storage() {
  static std::atomic<int> t{static_cast<int>(initial_threshold())};
  return t;
}

const char* label(LogLevel l) {
  switch (l) {
    case LogLevel::kDebug: return "DEBUG";
    case LogLevel::kInfo: return "INFO";
    case LogLevel::kWarn: return "WARN";
    case LogLevel::kError: return "ERROR";
  }
  return "?";
}

}  // namespace

void Logger::log(LogLevel level, const std::string& message) const {
  if (static_cast<int>(level) < threshold_storage().load()) return;
  const auto now = std::chrono::system_clock::now();
  const std::time_t secs = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  localtime_r(&secs, &tm);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%H:%M:%S", &tm);
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  std::fprintf(stderr, "%s.%03d [%s] [%s] %s\n", stamp, static_cast<int>(ms), label(level), name_.c_str(),
               message.c_str());
  std::fflush(stderr);
}

void Logger::set_threshold(LogLevel level) { threshold_storage().store(static_cast<int>(level)); }
LogLevel Logger::threshold() { return static_cast<LogLevel>(threshold_storage().load()); }

}  // namespace cornfusion::runtime
