// A small logger: one line per message, prefixed with level and the component's name.
#pragma once

#include <sstream>
#include <string>

namespace cornfusion::runtime {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

/// Writes "[LEVEL] [name] message" lines to stderr (whole lines, thread-safe).
/// The process-wide threshold comes from CORNFUSION_LOG_LEVEL (debug|info|warn|error, default info).
class Logger {
 public:
  explicit Logger(std::string name) : name_(std::move(name)) {}
  const std::string& name() const noexcept { return name_; }

  void log(LogLevel level, const std::string& message) const;
  void debug(const std::string& m) const { log(LogLevel::kDebug, m); }
  void info(const std::string& m) const { log(LogLevel::kInfo, m); }
  void warn(const std::string& m) const { log(LogLevel::kWarn, m); }
  void error(const std::string& m) const { log(LogLevel::kError, m); }

  static void set_threshold(LogLevel level);
  static LogLevel threshold();

 private:
  std::string name_;
};

}  // namespace cornfusion::runtime
