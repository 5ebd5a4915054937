#include <algorithm>
#include <cstdio>
#include <sstream>

#include "cornfusion/recording/mcap.hpp"

namespace cornfusion::recording {
namespace {

class InfoVisitor : public McapVisitor {
 public:
  explicit InfoVisitor(McapInfo& info) : info_(info) {}
  void on_schema(const McapSchema& s) override { schemas_[s.id] = s; }
  void on_channel(const McapChannel& c) override {
    McapTopicInfo t;
    t.channel_id = c.id;
    t.topic = c.topic;
    t.message_encoding = c.message_encoding;
    const auto it = schemas_.find(c.schema_id);
    if (it != schemas_.end()) {
      t.schema_name = it->second.name;
      t.schema_encoding = it->second.encoding;
    }
    index_[c.id] = info_.topics.size();
    info_.topics.push_back(std::move(t));
  }
  void on_message(const McapMessage& m) override {
    if (info_.messages == 0) info_.start_time = info_.end_time = m.log_time;
    info_.start_time = std::min(info_.start_time, m.log_time);
    info_.end_time = std::max(info_.end_time, m.log_time);
    ++info_.messages;
    ++info_.topics[index_.at(m.channel_id)].messages;
  }
  void on_chunk(const McapChunkInfo& c) override {
    ++info_.chunks;
    ++info_.chunk_compressions[c.compression];
  }
  void on_attachment(const McapAttachment&) override { ++info_.attachments; }
  void on_metadata(const McapMetadata&) override { ++info_.metadata; }
  void on_statistics(const McapStatistics& s) override {
    info_.has_statistics = true;
    info_.statistics = s;
  }
  void on_error(const McapError& e) override { info_.errors.push_back(e.what()); }

 private:
  McapInfo& info_;
  std::map<uint16_t, McapSchema> schemas_;
  std::map<uint16_t, std::size_t> index_;
};

std::string seconds(uint64_t ns) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%llu.%09llu", static_cast<unsigned long long>(ns / 1000000000u),
                static_cast<unsigned long long>(ns % 1000000000u));
  return buf;
}

}  // namespace

McapInfo mcap_info(const std::string& path) {
  McapInfo info;
  InfoVisitor v(info);
  info.read = read_mcap(path, v);
  std::sort(info.topics.begin(), info.topics.end(),
            [](const McapTopicInfo& a, const McapTopicInfo& b) { return a.topic < b.topic || (a.topic == b.topic && a.channel_id < b.channel_id); });
  return info;
}

std::string format_info(const std::string& path, const McapInfo& info) {
  std::ostringstream os;
  os << "file:        " << path << " (" << info.read.file_size << " bytes)\n";
  os << "profile:     " << (info.read.profile.empty() ? "(none)" : info.read.profile) << "\n";
  os << "library:     " << info.read.library << "\n";
  const double duration = info.messages ? static_cast<double>(info.end_time - info.start_time) * 1e-9 : 0.0;
  char d[32];
  std::snprintf(d, sizeof d, "%.3f", duration);
  os << "duration:    " << d << " s";
  if (info.messages) os << " (" << seconds(info.start_time) << " .. " << seconds(info.end_time) << ")";
  os << "\n";
  os << "messages: " << info.messages << "\n";
  os << "chunks:      " << info.chunks;
  if (info.chunks) {
    os << " (";
    bool first = true;
    for (const auto& [c, n] : info.chunk_compressions) {
      os << (first ? "" : ", ") << (c.empty() ? "uncompressed" : c) << ": " << n;
      first = false;
    }
    os << ")";
  }
  os << "\n";
  os << "attachments: " << info.attachments << "\n";
  os << "metadata:    " << info.metadata << "\n";
  os << "summary:     " << (info.read.has_summary ? "yes" : "no") << (info.has_statistics ? " (statistics)" : "") << "\n";
  if (info.read.truncated) os << "truncated:   yes (read up to the last complete record; no Footer)\n";
  os << "topics:      " << info.topics.size() << "\n";
  std::size_t wt = 0;
  std::size_t wy = 0;
  for (const auto& t : info.topics) {
    wt = std::max(wt, t.topic.size());
    wy = std::max(wy, (t.schema_name.empty() ? std::string("(no schema)") : t.schema_name).size());
  }
  for (const auto& t : info.topics) {
    const std::string type = t.schema_name.empty() ? "(no schema)" : t.schema_name;
    os << "  " << t.topic << std::string(wt - t.topic.size() + 2, ' ') << type << std::string(wy - type.size() + 2, ' ')
       << t.messages << " msgs  " << (t.message_encoding.empty() ? "-" : t.message_encoding);
    if (!t.schema_encoding.empty()) os << "/" << t.schema_encoding;
    os << "\n";
  }
  if (!info.errors.empty()) {
    os << "errors:      " << info.errors.size() << "\n";
    for (const std::string& e : info.errors) os << "  " << e << "\n";
  }
  return os.str();
}

}  // namespace cornfusion::recording
