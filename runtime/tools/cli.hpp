// The `corn` command line: the subcommands, and what they share (argument reading, stop signals).
// Exit codes of every subcommand: 0 success, 1 failure at run time, 2 usage or launch-file error.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/dds_options.hpp"
#include "cornfusion/runtime/launch.hpp"

namespace cornfusion::tools {

/// A wrong command line: main() prints it with the subcommand's usage and exits 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Exit codes.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

/// The words after a subcommand, with "--flag=value" split into "--flag" "value".
class Args {
 public:
  explicit Args(const std::vector<std::string>& words);
  bool done() const noexcept { return pos_ >= words_.size(); }
  /// The next word. @pre !done().
  const std::string& next() { return words_[pos_++]; }
  /// The value after flag `flag` (just taken). @throws UsageError if there is none.
  std::string value(const std::string& flag);
  /// The value of `flag` as seconds: a finite number >= 0. @throws UsageError.
  double seconds(const std::string& flag);
  /// The value of `flag` as an integer in [min, max]. @throws UsageError.
  int64_t integer(const std::string& flag, int64_t min, int64_t max);

 private:
  std::vector<std::string> words_;
  std::size_t pos_ = 0;
};

/// Whether `word` looks like an option ("--x" or "-x"), as opposed to a file, topic or override.
bool is_option(const std::string& word);
/// Whether `word` is a launch argument override "name:=value".
bool is_override(const std::string& word);

/// DDS settings of the commands that join a running graph (`corn topic ...`): --domain N,
/// --discovery localhost|multicast|peers, --peer IP (repeatable). Default: domain 0, localhost.
struct DdsFlags {
  runtime::DdsOptions options;
  /// Consumes `flag` (and its value) if it is one of the DDS flags; false otherwise.
  bool take(const std::string& flag, Args& args);
  /// @throws UsageError for contradictory flags (peers without --peer).
  runtime::DdsOptions finish() const;
};

/// The command line of the commands that take a launch file: FILE, name:=value overrides and
/// --process NAME (repeatable).
struct LaunchArgs {
  std::string file;
  std::vector<std::string> overrides;
  std::vector<std::string> processes;
};
/// Parses the rest of `args`; `own_option(word)` consumes a command's own options (and their
/// values) and returns false for words it does not know.
/// @throws UsageError for an unknown option, a second file, or no file.
LaunchArgs parse_launch_args(Args& args, const std::function<bool(const std::string&)>& own_option);

/// Loads every component library on component_search_path(); problems are printed as warnings.
void load_components();
/// load_launch_file(); a LaunchError is printed (file:line:column: message) and gives nullopt.
std::optional<runtime::LaunchDescription> load_launch(const std::string& file,
                                                       const std::vector<std::string>& overrides);
/// The processes named in `names` (all of them if empty), in file order.
/// @throws UsageError for a name the file does not have (the message lists those it has).
std::vector<const runtime::LaunchProcess*> select_processes(const runtime::LaunchDescription& launch,
                                                            const std::vector<std::string>& names);
/// One container's options for several processes: the first one's, with the largest thread
/// count, sim time if any uses it, and the names joined by '+'.
runtime::ContainerOptions merged_options(const std::vector<const runtime::LaunchProcess*>& processes);

/// SIGINT, SIGTERM and SIGHUP set a flag and call `hook` (which must be async-signal-safe; may be
/// null). SIGPIPE is ignored (a closed `| head` ends output, not the process).
void install_stop_handlers(void (*hook)() noexcept);
/// Whether a stop signal arrived since install_stop_handlers().
bool stop_requested() noexcept;

/// The subcommands. `args` are the words after the subcommand; each returns the exit code and
/// throws UsageError for a bad command line.
int cmd_launch(Args& args);
int cmd_container(Args& args);
int cmd_component(Args& args);
int cmd_topic(Args& args);
int cmd_graph(Args& args);

/// Usage text of a subcommand ("" = the overview).
std::string usage(const std::string& command);

/// The main() of a `corn <cmd>` program (corn-sim, corn-eval, corn-record, ...): "--help" / "-h" / "help"
/// prints `usage` on stdout (exit 0); no words at all prints it on stderr (exit 2) if `empty_is_usage_error`, else
/// goes to `fn` like any command line; then `fn(args)`'s exit code, a UsageError as "<name>: why" + usage
/// (exit 2), any other exception as "<name>: what" (exit 1).
int run_command(const char* name, const char* usage, int argc, char** argv, bool empty_is_usage_error,
                const std::function<int(Args&)>& fn);

}  // namespace cornfusion::tools
