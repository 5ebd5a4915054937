// corn-play (run as `corn play ...`): plays an MCAP file into the graph through the Player component:
// original timing (scaled by --rate), /clock from the log times, over DDS like `corn topic`.
#include <iostream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "cornfusion/runtime/container.hpp"

using namespace cornfusion;

namespace {

constexpr const char* kUsage =
    "usage: corn play FILE.mcap [--rate R] [--loop] [--topics TOPIC ...] [--no-clock] [--delay S]\n"
    "                 [--domain N] [--discovery MODE] [--peer IP]\n"
    "  Republishes the recording's messages with their original timing (x R) and /clock from their log\n"
    "  times, so processes with use_sim_time run on it. Ends at the end of the file (or Ctrl-C; never with --loop).\n";

runtime::Container* g_container = nullptr;
void on_stop() noexcept {
  if (g_container) g_container->request_shutdown();
}

int play(tools::Args& args) {
  tools::DdsFlags dds;
  std::string file;
  double rate = 1.0;
  double delay_s = 1.0;
  bool loop = false;
  bool clock = true;
  std::vector<std::string> topics;
  while (!args.done()) {
    const std::string a = args.next();
    if (dds.take(a, args)) continue;
    if (a == "--rate" || a == "-r") {
      rate = args.seconds(a);
      if (!(rate > 0.0)) throw tools::UsageError("--rate must be > 0");
    } else if (a == "--loop" || a == "-l") {
      loop = true;
    } else if (a == "--no-clock") {
      clock = false;
    } else if (a == "--delay") {
      delay_s = args.seconds(a);
    } else if (a == "--topics") {
      while (!args.done()) {
        const std::string t = args.next();
        if (tools::is_option(t)) {
          if (dds.take(t, args)) continue;
          throw tools::UsageError("after --topics: topics, then options before FILE (got '" + t + "')");
        }
        topics.push_back(t[0] == '/' ? t : "/" + t);
      }
    } else if (tools::is_option(a)) {
      throw tools::UsageError("unknown option '" + a + "'");
    } else if (file.empty()) {
      file = a;
    } else {
      throw tools::UsageError("one FILE only, got '" + file + "' and '" + a + "'");
    }
  }
  if (file.empty()) throw tools::UsageError("which file?");
  runtime::ContainerOptions co;
  co.process_name = "corn_play";
  co.dds = dds.finish();
  co.diagnostics_period_s = 0.0;
  tools::load_components();
  runtime::Container c(co);
  runtime::ComponentOptions o;
  o.name = "player";
  o.parameters = {{"file", file},   {"rate", rate},         {"loop", loop},
                  {"topics", topics}, {"publish_clock", clock}, {"start_delay_s", delay_s},
                  {"exit_at_end", !loop}};
  runtime::Component& player = c.add("cornfusion::recording::Player", o);
  g_container = &c;
  tools::install_stop_handlers(&on_stop);
  c.spin();
  const auto counters = player.counters();
  g_container = nullptr;
  std::cerr << "corn play: " << (counters.count("messages") ? counters.at("messages") : 0) << " messages published\n";
  for (const auto& [name, v] : counters) {
    if (name != "messages" && name != "passes" && name != "callback_exceptions" && v) std::cerr << "  " << name << ": " << v << "\n";
  }
  return c.exit_code() == 0 ? tools::kExitOk : tools::kExitFailure;
}

}  // namespace

int main(int argc, char** argv) { return tools::run_command("corn play", kUsage, argc, argv, false, play); }
