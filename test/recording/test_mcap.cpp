// The MCAP library (components/recording: mcap.hpp, ros2_bag.hpp): CRC, writer, reader, recovery of
// truncated and damaged files, info. Files go to a per-test temporary directory.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "cornfusion/recording/mcap.hpp"
#include "cornfusion/recording/ros2_bag.hpp"

namespace fs = std::filesystem;
using namespace cornfusion::recording;

namespace {

struct Msg {
  uint16_t channel;
  uint32_t sequence;
  uint64_t log_time;
  uint64_t publish_time;
  std::vector<uint8_t> data;
  bool operator==(const Msg& o) const {
    return channel == o.channel && sequence == o.sequence && log_time == o.log_time &&
           publish_time == o.publish_time && data == o.data;
  }
};

/// Everything a read reports.
struct Collect : McapVisitor {
  std::vector<McapSchema> schemas;
  std::vector<McapChannel> channels;
  std::vector<Msg> messages;
  std::vector<McapChunkInfo> chunks;
  std::vector<McapErrc> errors;
  std::string profile;
  void on_header(const std::string& p, const std::string&) override { profile = p; }
  void on_schema(const McapSchema& s) override { schemas.push_back(s); }
  void on_channel(const McapChannel& c) override { channels.push_back(c); }
  void on_message(const McapMessage& m) override {
    messages.push_back({m.channel_id, m.sequence, m.log_time, m.publish_time, std::vector<uint8_t>(m.data, m.data + m.size)});
  }
  void on_chunk(const McapChunkInfo& c) override { chunks.push_back(c); }
  void on_error(const McapError& e) override { errors.push_back(e.code()); }
};

class McapTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    dir_ = fs::temp_directory_path() / ("cornfusion_test_mcap_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  /// Writes `n` seeded messages on two channels (one schemaless) and returns them as written.
  std::vector<Msg> write_file(const std::string& file, Compression c, std::size_t chunk_size, int n,
                              uint32_t seed = 7) {
    McapWriterOptions o;
    o.compression = c;
    o.chunk_size = chunk_size;
    McapWriter w(file, o);
    const uint16_t s = w.add_schema("pkg/msg/A", "ros2msg", "int32 x\n");
    const uint16_t a = w.add_channel(s, "/a", "cdr", {{"offered_qos_profiles", "[]"}});
    const uint16_t b = w.add_channel(0, "/b", "json");
    std::mt19937 rng(seed);
    std::vector<Msg> out;
    uint32_t seq[3] = {0, 0, 0};
    for (int i = 0; i < n; ++i) {
      const uint16_t ch = (rng() % 3 == 0) ? b : a;
      std::vector<uint8_t> data(rng() % 300);
      for (auto& x : data) x = static_cast<uint8_t>(rng());
      const uint64_t t = 1000000000ull + static_cast<uint64_t>(i) * 10000000ull;
      w.write(ch, t, t + 5, data.data(), data.size());
      out.push_back({ch, seq[ch]++, t, t + 5, data});
    }
    w.close();
    return out;
  }

  static std::vector<uint8_t> bytes_of(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  static void put_bytes(const std::string& file, const std::vector<uint8_t>& b, std::size_t n) {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(n));
  }

  fs::path dir_;
};

// Hand-built records, for files our writer would never make.
struct Builder {
  std::vector<uint8_t> b;
  Builder() { b.insert(b.end(), kMcapMagic, kMcapMagic + 8); }
  template <typename T>
  static void u(std::vector<uint8_t>& v, T x) {
    const auto* p = reinterpret_cast<const uint8_t*>(&x);
    v.insert(v.end(), p, p + sizeof(T));
  }
  static void str(std::vector<uint8_t>& v, const std::string& s) {
    u<uint32_t>(v, static_cast<uint32_t>(s.size()));
    v.insert(v.end(), s.begin(), s.end());
  }
  void record(uint8_t op, const std::vector<uint8_t>& body) {
    b.push_back(op);
    u<uint64_t>(b, body.size());
    b.insert(b.end(), body.begin(), body.end());
  }
  void header() {
    std::vector<uint8_t> v;
    str(v, "ros2");
    str(v, "hand");
    record(0x01, v);
  }
  void schema(uint16_t id) {
    std::vector<uint8_t> v;
    u<uint16_t>(v, id);
    str(v, "pkg/msg/A");
    str(v, "ros2msg");
    str(v, "int32 x\n");
    record(0x03, v);
  }
  void channel(uint16_t id, uint16_t schema) {
    std::vector<uint8_t> v;
    u<uint16_t>(v, id);
    u<uint16_t>(v, schema);
    str(v, "/t" + std::to_string(id));
    str(v, "cdr");
    u<uint32_t>(v, 0);  // empty metadata map
    record(0x04, v);
  }
  void message(uint16_t ch, uint64_t t, uint8_t payload) {
    std::vector<uint8_t> v;
    u<uint16_t>(v, ch);
    u<uint32_t>(v, 0);
    u<uint64_t>(v, t);
    u<uint64_t>(v, t);
    v.push_back(payload);
    record(0x05, v);
  }
  void footer() {
    std::vector<uint8_t> v;
    u<uint64_t>(v, 0);
    u<uint64_t>(v, 0);
    u<uint32_t>(v, 0);
    record(0x02, v);
    b.insert(b.end(), kMcapMagic, kMcapMagic + 8);
  }
  void save(const std::string& file) const {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  }
};

}  // namespace

TEST(Crc32, MatchesTheCheckValueOfCrc32IsoHdlc) {
  const char* s = "123456789";
  EXPECT_EQ(crc32(s, 9), 0xCBF43926u);
  EXPECT_EQ(crc32(s, 0), 0u);
}

TEST(Crc32, ContinuesAcrossPieces) {
  std::vector<uint8_t> data(1001);
  std::mt19937 rng(3);
  for (auto& x : data) x = static_cast<uint8_t>(rng());
  const uint32_t whole = crc32(data.data(), data.size());
  for (std::size_t cut : {std::size_t{0}, std::size_t{1}, std::size_t{7}, std::size_t{8}, std::size_t{500}, std::size_t{1000}}) {
    EXPECT_EQ(crc32(data.data() + cut, data.size() - cut, crc32(data.data(), cut)), whole) << "cut " << cut;
  }
}

TEST(Compression, ParsesTheRegistryNames) {
  EXPECT_EQ(parse_compression("zstd"), Compression::kZstd);
  EXPECT_EQ(parse_compression("lz4"), Compression::kLz4);
  EXPECT_EQ(parse_compression(""), Compression::kNone);
  EXPECT_EQ(parse_compression("none"), Compression::kNone);
  EXPECT_THROW(parse_compression("bz2"), std::invalid_argument);
  EXPECT_STREQ(to_string(Compression::kNone), "");
}

class McapRoundTrip : public McapTest, public ::testing::WithParamInterface<Compression> {};

TEST_P(McapRoundTrip, ReadsBackEveryMessageInOrder) {
  const std::string f = path("round.mcap");
  const auto written = write_file(f, GetParam(), 2000, 300);
  Collect c;
  const McapReadResult r = read_mcap(f, c);
  EXPECT_FALSE(r.truncated);
  EXPECT_TRUE(r.has_data_end);
  EXPECT_TRUE(r.has_summary);
  EXPECT_EQ(r.errors, 0u);
  EXPECT_EQ(r.profile, "ros2");
  EXPECT_EQ(c.messages, written);
  ASSERT_EQ(c.channels.size(), 2u);
  EXPECT_EQ(c.channels[0].metadata.at("offered_qos_profiles"), "[]");
  EXPECT_EQ(c.channels[1].schema_id, 0);
  ASSERT_GT(c.chunks.size(), 5u);  // 2000-byte chunks
  for (const auto& ch : c.chunks) EXPECT_EQ(ch.compression, to_string(GetParam()));
}

TEST_P(McapRoundTrip, SummaryHasTheChannelsAndStatistics) {
  const std::string f = path("summary.mcap");
  const auto written = write_file(f, GetParam(), 4096, 200);
  const McapChannels ch = read_mcap_channels(f);
  EXPECT_TRUE(ch.from_summary);
  ASSERT_EQ(ch.channels.size(), 2u);
  EXPECT_EQ(ch.channels.at(1).topic, "/a");
  EXPECT_EQ(ch.schemas.at(1).name, "pkg/msg/A");
  const McapInfo info = mcap_info(f);
  ASSERT_TRUE(info.has_statistics);
  EXPECT_EQ(info.statistics.message_count, written.size());
  EXPECT_EQ(info.statistics.chunk_count, info.chunks);
  EXPECT_EQ(info.statistics.message_start_time, written.front().log_time);
  EXPECT_EQ(info.statistics.message_end_time, written.back().log_time);
  uint64_t on_a = 0;
  for (const auto& m : written) on_a += m.channel == 1;
  EXPECT_EQ(info.statistics.channel_message_counts.at(1), on_a);
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapRoundTrip,
                         ::testing::Values(Compression::kNone, Compression::kZstd, Compression::kLz4),
                         [](const auto& i) { return std::string(i.param == Compression::kNone ? "none" : to_string(i.param)); });

TEST_F(McapTest, FileStartsAndEndsWithTheMagic) {
  const std::string f = path("magic.mcap");
  write_file(f, Compression::kZstd, 4096, 10);
  const auto b = bytes_of(f);
  ASSERT_GT(b.size(), 16u);
  EXPECT_EQ(std::memcmp(b.data(), kMcapMagic, 8), 0);
  EXPECT_EQ(std::memcmp(b.data() + b.size() - 8, kMcapMagic, 8), 0);
  EXPECT_EQ(b[8], 0x01);            // Header first
  EXPECT_EQ(b[b.size() - 37], 0x02);  // Footer last
}

TEST_F(McapTest, EmptyRecordingIsValid) {
  const std::string f = path("empty.mcap");
  {
    McapWriter w(f);
    w.close();
  }
  Collect c;
  const McapReadResult r = read_mcap(f, c);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.errors, 0u);
  EXPECT_TRUE(c.messages.empty());
  EXPECT_NE(format_info(f, mcap_info(f)).find("\nmessages: 0\n"), std::string::npos);
}

// A recording cut anywhere (crash, kill) reads up to its last complete chunk: the messages read are
// exactly those of the chunks that lie wholly before the cut, in order.
TEST_F(McapTest, TruncatedFileRecoversEveryCompleteChunk) {
  const std::string f = path("full.mcap");
  const auto written = write_file(f, Compression::kZstd, 1500, 200);
  const auto bytes = bytes_of(f);
  Collect full;
  read_mcap(f, full);
  // Message count of the chunks whose record ends at or before each byte offset.
  std::vector<std::pair<uint64_t, std::size_t>> ends;  // (end offset of chunk record, messages so far)
  {
    std::size_t so_far = 0;
    for (const auto& ch : full.chunks) {
      // Count the chunk's messages: those with log times in its range (times are unique and increasing).
      for (const auto& m : written) so_far += m.log_time >= ch.message_start_time && m.log_time <= ch.message_end_time;
      const uint64_t record = 1 + 8 + 8 + 8 + 8 + 4 + 4 + ch.compression.size() + 8 + ch.compressed_size;
      ends.emplace_back(ch.offset + record, so_far);
    }
  }
  ASSERT_GT(ends.size(), 10u);
  const std::string cut_file = path("cut.mcap");
  for (std::size_t cut = 8; cut < bytes.size(); cut += 97) {
    put_bytes(cut_file, bytes, cut);
    Collect c;
    McapReadResult r;
    ASSERT_NO_THROW(r = read_mcap(cut_file, c)) << "cut at " << cut;
    EXPECT_TRUE(r.truncated) << "cut at " << cut;
    std::size_t expected = 0;
    for (const auto& [end, n] : ends) {
      if (end <= cut) expected = n;
    }
    ASSERT_EQ(c.messages.size(), expected) << "cut at " << cut;
    EXPECT_TRUE(std::equal(c.messages.begin(), c.messages.end(), written.begin())) << "cut at " << cut;
  }
  // No Footer: the channels come from a scan instead of the summary.
  put_bytes(cut_file, bytes, static_cast<std::size_t>(ends.back().first));
  const McapChannels ch = read_mcap_channels(cut_file);
  EXPECT_FALSE(ch.from_summary);
  EXPECT_EQ(ch.channels.size(), 2u);
  EXPECT_NE(format_info(cut_file, mcap_info(cut_file)).find("truncated:   yes"), std::string::npos);
}

TEST_F(McapTest, DamagedChunkIsSkippedAndTheRestIsRead) {
  for (Compression comp : {Compression::kNone, Compression::kZstd, Compression::kLz4}) {
    const std::string f = path("damaged.mcap");
    const auto written = write_file(f, comp, 1500, 100);
    Collect full;
    read_mcap(f, full);
    ASSERT_GT(full.chunks.size(), 3u);
    const McapChunkInfo& victim = full.chunks[2];
    auto bytes = bytes_of(f);
    const uint64_t data_at = victim.offset + 1 + 8 + 8 + 8 + 8 + 4 + 4 + victim.compression.size() + 8;
    bytes[static_cast<std::size_t>(data_at + victim.compressed_size / 2)] ^= 0x5A;
    put_bytes(f, bytes, bytes.size());
    Collect c;
    const McapReadResult r = read_mcap(f, c);
    EXPECT_FALSE(r.truncated);
    std::size_t in_victim = 0;
    for (const auto& m : written) in_victim += m.log_time >= victim.message_start_time && m.log_time <= victim.message_end_time;
    EXPECT_EQ(c.messages.size(), written.size() - in_victim) << to_string(comp);
    ASSERT_GE(c.errors.size(), 2u) << to_string(comp);  // the chunk, then the data section CRC
    EXPECT_TRUE(c.errors.front() == McapErrc::kCrcMismatch || c.errors.front() == McapErrc::kDecompress);
    EXPECT_EQ(c.errors.back(), McapErrc::kCrcMismatch);
  }
}

TEST_F(McapTest, CrcValidationCanBeTurnedOff) {
  const std::string f = path("nocrc.mcap");
  write_file(f, Compression::kNone, 1500, 50);
  Collect full;
  read_mcap(f, full);
  auto bytes = bytes_of(f);
  const McapChunkInfo& ch = full.chunks[1];
  const uint64_t data_at = ch.offset + 1 + 8 + 8 + 8 + 8 + 4 + 4 + 8;
  bytes[static_cast<std::size_t>(data_at + ch.compressed_size - 1)] ^= 0x01;  // last payload byte of a message
  put_bytes(f, bytes, bytes.size());
  Collect c;
  McapReadOptions o;
  o.validate_crcs = false;
  const McapReadResult r = read_mcap(f, c, o);
  EXPECT_EQ(r.errors, 0u);
  EXPECT_EQ(c.messages.size(), full.messages.size());
}

TEST_F(McapTest, UnknownOpcodesAreSkipped) {
  Builder b;
  b.header();
  b.record(0x80, {1, 2, 3});  // an application extension
  b.schema(1);
  b.channel(1, 1);
  b.record(0x55, {});  // reserved, unknown to us
  b.message(1, 10, 42);
  b.footer();
  b.save(path("ext.mcap"));
  Collect c;
  const McapReadResult r = read_mcap(path("ext.mcap"), c);
  EXPECT_EQ(r.unknown_records, 2u);
  EXPECT_EQ(r.errors, 0u);
  ASSERT_EQ(c.messages.size(), 1u);
  EXPECT_EQ(c.messages[0].data, std::vector<uint8_t>{42});
}

TEST_F(McapTest, MessageOnUnknownChannelIsAnErrorAndReadingGoesOn) {
  Builder b;
  b.header();
  b.schema(1);
  b.channel(1, 1);
  b.message(7, 5, 1);  // channel 7 never defined
  b.message(1, 6, 2);
  b.footer();
  b.save(path("unknown.mcap"));
  Collect c;
  const McapReadResult r = read_mcap(path("unknown.mcap"), c);
  ASSERT_EQ(c.errors.size(), 1u);
  EXPECT_EQ(c.errors[0], McapErrc::kUnknownChannel);
  EXPECT_EQ(r.errors, 1u);
  ASSERT_EQ(c.messages.size(), 1u);
  EXPECT_EQ(c.messages[0].data, std::vector<uint8_t>{2});
}

TEST_F(McapTest, MalformedRecordIsAnErrorAndReadingGoesOn) {
  Builder b;
  b.header();
  b.schema(1);
  b.record(0x04, {1, 0, 1, 0, 200, 0, 0, 0});  // a channel whose topic length runs past the record
  b.channel(2, 1);
  b.message(2, 6, 9);
  b.footer();
  b.save(path("malformed.mcap"));
  Collect c;
  read_mcap(path("malformed.mcap"), c);
  ASSERT_EQ(c.errors.size(), 1u);
  EXPECT_EQ(c.errors[0], McapErrc::kBadRecord);
  ASSERT_EQ(c.messages.size(), 1u);
}

TEST_F(McapTest, UnchunkedFileWithoutSummaryIsRead) {
  Builder b;
  b.header();
  b.schema(1);
  b.channel(1, 1);
  b.channel(2, 0);
  for (int i = 0; i < 5; ++i) b.message(static_cast<uint16_t>(1 + i % 2), static_cast<uint64_t>(100 + i), static_cast<uint8_t>(i));
  b.footer();
  b.save(path("plain.mcap"));
  const McapInfo info = mcap_info(path("plain.mcap"));
  EXPECT_EQ(info.messages, 5u);
  EXPECT_EQ(info.chunks, 0u);
  EXPECT_FALSE(info.read.has_summary);
  EXPECT_TRUE(info.errors.empty());
  EXPECT_EQ(read_mcap_channels(path("plain.mcap")).channels.size(), 2u);
}

TEST_F(McapTest, NotAnMcapFileThrowsNotMcap) {
  put_bytes(path("text.mcap"), std::vector<uint8_t>{'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd'}, 11);
  put_bytes(path("zero.mcap"), {}, 0);
  Collect c;
  for (const char* name : {"text.mcap", "zero.mcap"}) {
    try {
      read_mcap(path(name), c);
      ADD_FAILURE() << name << " was read";
    } catch (const McapError& e) {
      EXPECT_EQ(e.code(), McapErrc::kNotMcap) << name;
    }
  }
  try {
    read_mcap(path("does_not_exist.mcap"), c);
    ADD_FAILURE() << "a missing file was read";
  } catch (const McapError& e) {
    EXPECT_EQ(e.code(), McapErrc::kIo);
  }
}

TEST_F(McapTest, WriterRejectsUnknownChannelAndUnwritablePath) {
  McapWriter w(path("w.mcap"));
  const uint8_t x = 1;
  EXPECT_THROW(w.write(3, 0, 0, &x, 1), std::invalid_argument);
  EXPECT_THROW(w.add_channel(9, "/t", "cdr"), std::invalid_argument);
  try {
    McapWriter bad(path("no/such/dir/w.mcap"));
    ADD_FAILURE() << "wrote into a missing directory";
  } catch (const McapError& e) {
    EXPECT_EQ(e.code(), McapErrc::kIo);
  }
}

TEST_F(McapTest, InfoPrintsProfileTopicsAndMessageCount) {
  const std::string f = path("info.mcap");
  const auto written = write_file(f, Compression::kLz4, 2000, 120);
  const std::string text = format_info(f, mcap_info(f));
  EXPECT_NE(text.find("profile:     ros2\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nmessages: " + std::to_string(written.size()) + "\n"), std::string::npos) << text;
  EXPECT_NE(text.find("lz4: "), std::string::npos) << text;
  EXPECT_NE(text.find("/a  pkg/msg/A"), std::string::npos) << text;
  EXPECT_NE(text.find("(no schema)"), std::string::npos) << text;
  EXPECT_NE(text.find("duration:    1.190 s"), std::string::npos) << text;  // 119 steps of 10 ms
}

TEST(OfferedQos, RoundTripsThroughRosbag2Yaml) {
  std::vector<QosProfile> in(2);
  in[0].reliable = false;
  in[0].depth = 5;
  in[1].transient_local = true;
  in[1].depth = 1;
  const std::string yaml = offered_qos_profiles_yaml(in);
  EXPECT_NE(yaml.find("- history: 1\n  depth: 5\n  reliability: 2\n  durability: 2\n"), std::string::npos) << yaml;
  const auto out = parse_offered_qos_profiles(yaml);
  ASSERT_TRUE(out.has_value());
  EXPECT_EQ(*out, in);
  EXPECT_EQ(parse_offered_qos_profiles("[]")->size(), 0u);
  EXPECT_FALSE(parse_offered_qos_profiles("reliability: 1").has_value());
}

TEST(OfferedQos, ReadsOurRuntimeQosText) {
  const QosProfile p = qos_from_text("best_effort/keep_last(5)/volatile");
  EXPECT_FALSE(p.reliable);
  EXPECT_EQ(p.depth, 5u);
  EXPECT_FALSE(p.transient_local);
  EXPECT_TRUE(qos_from_text("reliable/keep_last(1)/transient_local").transient_local);
}
