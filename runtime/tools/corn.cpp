// corn: the one command-line tool of cornfusion. See docs/distributed.md and `corn --help`.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <exception>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "cli.hpp"

namespace cornfusion::tools {

std::string usage(const std::string& command) {
  static const std::map<std::string, std::string> texts = {
      {"launch",
       "usage: corn launch FILE [name:=value ...] [--process NAME ...] [--single-process] [--strict-graph]\n"
       "                   [--duration SECONDS] [--stop-timeout SECONDS]\n"
       "  Starts one container process per process of FILE (only the named ones with --process; all in\n"
       "  one with --single-process), prefixes their output with [name], respawns them if the file says\n"
       "  so, and stops them all on Ctrl-C / SIGTERM or after --duration.\n"},
      {"container",
       "usage: corn container FILE [name:=value ...] [--process NAME ...] [--strict-graph]\n"
       "                      [--discovery-wait SECONDS]\n"
       "  Runs the components of the named processes (all without --process) in this process until\n"
       "  Ctrl-C / SIGTERM; what `corn launch` runs for each process.\n"},
      {"component",
       "usage: corn component list [--params | --markdown [CLASS]]\n"
       "  The component classes of the libraries on the search path ($CORNFUSION_COMPONENT_PATH, then\n"
       "  <prefix>/lib/components), with --params their parameters, with --markdown their parameter\n"
       "  tables (one class with CLASS) as in the docs.\n"},
      {"topic",
       "usage: corn topic list [DDS] [--wait S]\n"
       "       corn topic info TOPIC [DDS] [--wait S]\n"
       "       corn topic echo TOPIC [DDS] [--type T] [--qos PROFILE] [--once | --count N] [--full]\n"
       "                       [--truncate-length N] [--wait S] [--duration S]\n"
       "       corn topic hz TOPIC [DDS] [--type T] [--qos PROFILE] [--window N] [--wait S] [--duration S]\n"
       "  DDS: [--domain N] [--discovery localhost|multicast|peers] [--peer IP ...]; default domain 0,\n"
       "  localhost discovery (as launch files' default).\n"},
      {"graph",
       "usage: corn graph FILE [name:=value ...] [--process NAME ...]\n"
       "  Prints the launch file's graph as Graphviz dot (corn graph f.yaml | dot -Tsvg > f.svg).\n"},
      {"sim",
       "usage: corn sim render SCENARIO [--frame N] [--out DIR] [name:=value ...]\n"
       "  Renders a simulator scenario's camera frame N and LiDAR sweep to PNGs (corn sim --help).\n"},
      {"record",
       "usage: corn record [TOPIC ...] [--all] -o FILE.mcap [--compression zstd|lz4|none] [--duration S] [DDS]\n"
       "  Records topics of the running graph into an MCAP file, ROS 2 profile (corn record --help).\n"},
      {"play",
       "usage: corn play FILE.mcap [--rate R] [--loop] [--topics TOPIC ...] [DDS]\n"
       "  Republishes a recording with its timing and /clock (corn play --help).\n"},
      {"bag",
       "usage: corn bag info FILE.mcap\n"
       "  Profile, topics, types, message counts, duration, chunk compression of an MCAP file.\n"},
  };
  if (const auto it = texts.find(command); it != texts.end()) return it->second;
  std::string all = "usage: corn COMMAND ...\n\ncommands:\n";
  for (const auto& [name, text] : texts) all += "\n" + text;
  return all + "\ncorn COMMAND --help shows one command's usage.\n";
}

/// `name` in the directory of this executable, or "" if there is no such executable file.
std::string tool_path(const std::string& name) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const std::filesystem::path p = self.parent_path() / name;
  return ::access(p.c_str(), X_OK) == 0 ? p.string() : std::string();
}

}  // namespace cornfusion::tools

int main(int argc, char** argv) {
  using namespace cornfusion::tools;
  const std::vector<std::string> words(argv + 1, argv + argc);
  if (words.empty()) {
    std::cerr << usage("");
    return kExitUsage;
  }
  const std::string command = words[0];
  if (command == "--help" || command == "-h" || command == "help") {
    std::cout << usage(words.size() > 1 ? words[1] : "");
    return kExitOk;
  }
  const std::map<std::string, int (*)(Args&)> commands = {
      {"launch", cmd_launch}, {"container", cmd_container}, {"component", cmd_component},
      {"topic", cmd_topic},   {"graph", cmd_graph},
  };
  const auto it = commands.find(command);
  if (it == commands.end() && command.find('/') == std::string::npos) {
    // Commands of other parts of the project are their own programs next to this one: corn-<command>.
    const std::string external = tool_path("corn-" + command);
    if (!external.empty()) {
      std::vector<char*> argv2{const_cast<char*>(external.c_str())};
      for (int i = 2; i < argc; ++i) argv2.push_back(argv[i]);
      argv2.push_back(nullptr);
      ::execv(external.c_str(), argv2.data());
      std::cerr << "corn: cannot run " << external << ": " << std::strerror(errno) << "\n";
      return kExitFailure;
    }
  }
  if (it == commands.end()) {
    std::cerr << "corn: unknown command '" << command << "'\n\n" << usage("");
    return kExitUsage;
  }
  const std::vector<std::string> rest(words.begin() + 1, words.end());
  for (const std::string& w : rest) {
    if (w == "--help" || w == "-h") {
      std::cout << usage(command);
      return kExitOk;
    }
  }
  try {
    Args args(rest);
    return it->second(args);
  } catch (const UsageError& e) {
    std::cerr << "corn " << command << ": " << e.what() << "\n\n" << usage(command);
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "corn " << command << ": error: " << e.what() << "\n";
    return kExitFailure;
  }
}
