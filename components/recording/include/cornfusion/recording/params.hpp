// Parameters of the recorder and player components (component.cpp). Plain aggregates; describe()
// declares them for the runtime (launch-file validation, `corn component list --params`).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cornfusion::recording {

/// cornfusion::recording::Recorder: subscribes to topics of any of our types and writes them to an MCAP
/// file in the ROS 2 profile (docs/recording.md).
struct RecorderParams {
  std::string output = "recording.mcap";  ///< the file written (truncated when the component starts)
  std::vector<std::string> topics;        ///< topics to record (each as soon as a publisher is seen)
  bool all = false;                       ///< record every topic that has a publisher (plus `topics`)
  std::vector<std::string> exclude;       ///< topics never recorded (with `all`)
  std::string compression = "zstd";       ///< chunk compression: zstd, lz4 or none
  int64_t chunk_size_kb = 4096;           ///< [KiB] uncompressed records per chunk
  double flush_period_s = 1.0;            ///< [s, wall] the chunk being filled is written at least this often
  double discovery_period_s = 0.1;        ///< [s, wall] how often new publishers are looked for
  int64_t queue_depth = 200;              ///< [messages] per topic subscription queue (keep last)

  template <typename B>
  static void describe(B& p) {
    using P = RecorderParams;
    p.field("output", &P::output, "the MCAP file written (created or truncated at start)");
    p.field("topics", &P::topics, "topics to record, each from the moment a publisher of it is seen");
    p.field("all", &P::all, "record every topic that has a publisher (besides `topics`)");
    p.field("exclude", &P::exclude, "topics never recorded (with `all`)");
    p.field("compression", &P::compression, "chunk compression").choices({"zstd", "lz4", "none"});
    p.field("chunk_size_kb", &P::chunk_size_kb, "uncompressed records per chunk [KiB]").range(1, 1 << 20);
    p.field("flush_period_s", &P::flush_period_s, "the chunk being filled is written at least this often [s, wall]")
        .range(0.01, 3600.0);
    p.field("discovery_period_s", &P::discovery_period_s, "how often new publishers are looked for [s, wall]")
        .range(0.01, 60.0);
    p.field("queue_depth", &P::queue_depth, "subscription queue per topic, keep last [messages]").range(1, 100000);
    p.check("topics", [](const P& v) -> std::string {
      return v.all || !v.topics.empty() ? "" : "give topics to record, or all: true";
    });
  }
};

/// cornfusion::recording::Player: republishes an MCAP file's messages with their original timing, and
/// /clock with their log times, so a graph on sim time runs on the recording (docs/recording.md).
struct PlayerParams {
  std::string file;                 ///< the MCAP file played
  double rate = 1.0;                ///< playback speed (2 = twice as fast as recorded)
  bool loop = false;                ///< start again at the end (times keep increasing)
  std::vector<std::string> topics;  ///< topics played (empty = all)
  bool publish_clock = true;        ///< publish /clock (rosgraph_msgs/Clock) from the log times
  double clock_period_s = 0.01;     ///< [s, wall] /clock is published at least this often between messages
  double start_delay_s = 0.5;       ///< [s, wall] before the first message (subscribers connect)
  bool exit_at_end = false;         ///< ask the process to exit at the end of the file (not with loop)

  template <typename B>
  static void describe(B& p) {
    using P = PlayerParams;
    p.field("file", &P::file, "the MCAP file played");
    p.field("rate", &P::rate, "playback speed, 1 = as recorded").range(0.001, 1000.0);
    p.field("loop", &P::loop, "start again at the end (sim time keeps increasing)");
    p.field("topics", &P::topics, "topics played (empty = all)");
    p.field("publish_clock", &P::publish_clock, "publish /clock from the messages' log times");
    p.field("clock_period_s", &P::clock_period_s, "/clock at least this often between messages [s, wall]")
        .range(0.001, 10.0);
    p.field("start_delay_s", &P::start_delay_s, "wait before the first message [s, wall]").range(0.0, 3600.0);
    p.field("exit_at_end", &P::exit_at_end, "ask the process to exit at the end of the file");
    p.check("file", [](const P& v) -> std::string { return v.file.empty() ? "which file? (file: PATH.mcap)" : ""; });
  }
};

}  // namespace cornfusion::recording
