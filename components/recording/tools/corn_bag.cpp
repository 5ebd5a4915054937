// corn-bag (run as `corn bag ...`): what is in an MCAP file.
//   corn bag info FILE
#include <iostream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "cornfusion/recording/mcap.hpp"

using namespace cornfusion;

namespace {

constexpr const char* kUsage =
    "usage: corn bag info FILE.mcap\n"
    "  Profile, library, duration, message count (total and per topic), types, chunks and their\n"
    "  compression, of any MCAP file (read whole: with or without summary; a truncated file is read up to\n"
    "  its last complete record). Exit code 1 if the file has damage (listed under errors:).\n";

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> words(argv + 1, argv + argc);
  if (words.empty() || words[0] == "--help" || words[0] == "-h" || words[0] == "help") {
    (words.empty() ? std::cerr : std::cout) << kUsage;
    return words.empty() ? tools::kExitUsage : tools::kExitOk;
  }
  if (words[0] != "info") {
    std::cerr << "corn bag: unknown command '" << words[0] << "'\n" << kUsage;
    return tools::kExitUsage;
  }
  if (words.size() != 2 || tools::is_option(words[1])) {
    std::cerr << "corn bag info: one FILE\n" << kUsage;
    return tools::kExitUsage;
  }
  try {
    const recording::McapInfo info = recording::mcap_info(words[1]);
    std::cout << recording::format_info(words[1], info);
    return info.errors.empty() ? tools::kExitOk : tools::kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "corn bag info: " << e.what() << "\n";
    return tools::kExitFailure;
  }
}
