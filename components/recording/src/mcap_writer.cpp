#include <algorithm>
#include <cerrno>
#include <cstring>

#include "bytes.hpp"
#include "codec.hpp"
#include "cornfusion/recording/mcap.hpp"

namespace cornfusion::recording {

using detail::Bytes;

const char* to_counter(McapErrc code) {
  switch (code) {
    case McapErrc::kIo: return "io_error";
    case McapErrc::kNotMcap: return "not_mcap";
    case McapErrc::kTruncated: return "truncated";
    case McapErrc::kBadRecord: return "bad_record";
    case McapErrc::kCrcMismatch: return "crc_mismatch";
    case McapErrc::kDecompress: return "decompress_failed";
    case McapErrc::kUnsupported: return "unsupported_compression";
    case McapErrc::kUnknownChannel: return "unknown_channel";
  }
  return "error";
}

const char* to_string(Compression c) {
  switch (c) {
    case Compression::kNone: return "";
    case Compression::kZstd: return "zstd";
    case Compression::kLz4: return "lz4";
  }
  return "";
}

Compression parse_compression(const std::string& name) {
  if (name.empty() || name == "none") return Compression::kNone;
  if (name == "zstd") return Compression::kZstd;
  if (name == "lz4") return Compression::kLz4;
  throw std::invalid_argument("unknown compression '" + name + "' (zstd, lz4, none)");
}

McapWriter::McapWriter(const std::string& path, McapWriterOptions options) : options_(std::move(options)) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw McapError(McapErrc::kIo, "cannot create " + path + ": " + std::strerror(errno));
  record_.clear();
  Bytes b(record_);
  b.raw(kMcapMagic, sizeof(kMcapMagic));
  const std::size_t at = b.begin_record(Opcode::kHeader);
  b.str(options_.profile);
  b.str(options_.library);
  b.end_record(at);
  put(record_.data(), record_.size());
  if (std::fflush(file_) != 0) throw McapError(McapErrc::kIo, "cannot write " + path + ": " + std::strerror(errno));
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {  // a destructor does not throw; close() explicitly to see the error
  }
  if (file_) std::fclose(file_);
}

void McapWriter::check_open() const {
  if (!file_) throw std::logic_error("McapWriter used after close()");
}

void McapWriter::put(const void* data, std::size_t size) {
  if (size == 0) return;
  if (std::fwrite(data, 1, size, file_) != size) {
    throw McapError(McapErrc::kIo, std::string("cannot write the MCAP file: ") + std::strerror(errno));
  }
  data_crc_ = crc32(data, size, data_crc_);
  offset_ += size;
}

uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  check_open();
  if (schemas_.size() >= 0xFFFEu) throw std::length_error("an MCAP file holds at most 65534 schemas");
  McapSchema s{static_cast<uint16_t>(schemas_.size() + 1), name, encoding, data};
  record_.clear();
  Bytes b(record_);
  const std::size_t at = b.begin_record(Opcode::kSchema);
  b.u<uint16_t>(s.id);
  b.str(s.name);
  b.str(s.encoding);
  b.str(s.data);  // uint32 length-prefixed bytes
  b.end_record(at);
  put(record_.data(), record_.size());
  schemas_.push_back(std::move(s));
  ++stats_.schema_count;
  return schemas_.back().id;
}

uint16_t McapWriter::add_channel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                                 const std::map<std::string, std::string>& metadata) {
  check_open();
  if (schema_id > schemas_.size()) throw std::invalid_argument("unknown schema id " + std::to_string(schema_id));
  if (channels_.size() >= 0xFFFEu) throw std::length_error("an MCAP file holds at most 65534 channels");
  McapChannel c{static_cast<uint16_t>(channels_.size() + 1), schema_id, topic, message_encoding, metadata};
  record_.clear();
  Bytes b(record_);
  const std::size_t at = b.begin_record(Opcode::kChannel);
  b.u<uint16_t>(c.id);
  b.u<uint16_t>(c.schema_id);
  b.str(c.topic);
  b.str(c.message_encoding);
  b.map(c.metadata);
  b.end_record(at);
  put(record_.data(), record_.size());
  channels_.push_back(std::move(c));
  sequences_.push_back(0);
  ++stats_.channel_count;
  return channels_.back().id;
}

void McapWriter::write(uint16_t channel_id, uint64_t log_time, uint64_t publish_time, const uint8_t* data,
                       std::size_t size) {
  check_open();
  if (channel_id == 0 || channel_id > channels_.size()) {
    throw std::invalid_argument("unknown channel id " + std::to_string(channel_id));
  }
  if (chunk_index_.empty()) {
    chunk_start_ = log_time;
    chunk_end_ = log_time;
  }
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  chunk_index_[channel_id].emplace_back(log_time, chunk_.size());
  Bytes b(chunk_);
  const std::size_t at = b.begin_record(Opcode::kMessage);
  b.u<uint16_t>(channel_id);
  b.u<uint32_t>(sequences_[channel_id - 1u]++);
  b.u<uint64_t>(log_time);
  b.u<uint64_t>(publish_time);
  b.raw(data, size);
  b.end_record(at);
  if (stats_.message_count == 0) {
    stats_.message_start_time = log_time;
    stats_.message_end_time = log_time;
  }
  stats_.message_start_time = std::min(stats_.message_start_time, log_time);
  stats_.message_end_time = std::max(stats_.message_end_time, log_time);
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];
  if (chunk_.size() >= options_.chunk_size) write_chunk();
}

void McapWriter::write_chunk() {
  if (chunk_index_.empty()) return;
  const uint32_t crc = crc32(chunk_.data(), chunk_.size());
  const bool plain = options_.compression == Compression::kNone;  // written as they are: no copy
  if (!plain) detail::compress(options_.compression, options_.compression_level, chunk_.data(), chunk_.size(), compressed_);
  const std::vector<uint8_t>& records = plain ? chunk_ : compressed_;
  ChunkIndexEntry e;
  e.start = chunk_start_;
  e.end = chunk_end_;
  e.offset = offset_;
  e.compressed = records.size();
  e.uncompressed = chunk_.size();
  record_.clear();
  Bytes b(record_);
  b.u<uint8_t>(static_cast<uint8_t>(Opcode::kChunk));
  const std::string compression = to_string(options_.compression);
  b.u<uint64_t>(8 + 8 + 8 + 4 + 4 + compression.size() + 8 + records.size());
  b.u<uint64_t>(chunk_start_);
  b.u<uint64_t>(chunk_end_);
  b.u<uint64_t>(chunk_.size());
  b.u<uint32_t>(crc);
  b.str(compression);
  b.u<uint64_t>(records.size());
  put(record_.data(), record_.size());
  put(records.data(), records.size());
  e.length = offset_ - e.offset;
  // One Message Index record per channel in the chunk, right after it.
  record_.clear();
  const uint64_t index_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    e.index_offsets[channel] = index_start + record_.size();
    Bytes r(record_);
    const std::size_t at = r.begin_record(Opcode::kMessageIndex);
    r.u<uint16_t>(channel);
    const std::size_t arr = r.begin_length32();
    for (const auto& [t, off] : entries) {
      r.u<uint64_t>(t);
      r.u<uint64_t>(off);
    }
    r.end_length32(arr);
    r.end_record(at);
  }
  put(record_.data(), record_.size());
  e.index_length = record_.size();
  chunk_indexes_.push_back(std::move(e));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_index_.clear();
  // A whole chunk reaches the OS at once: a crash from now on loses nothing of it.
  if (std::fflush(file_) != 0) throw McapError(McapErrc::kIo, std::string("cannot write: ") + std::strerror(errno));
}

void McapWriter::flush() {
  check_open();
  write_chunk();
  if (std::fflush(file_) != 0) throw McapError(McapErrc::kIo, std::string("cannot write: ") + std::strerror(errno));
}

void McapWriter::close() {
  if (!file_) return;
  try {
    finish();
  } catch (...) {
    if (file_) std::fclose(file_);  // not again from the destructor: the file stays as far as it got
    file_ = nullptr;
    throw;
  }
}

void McapWriter::finish() {
  write_chunk();
  // Data End: CRC of everything so far (magic included).
  record_.clear();
  {
    Bytes b(record_);
    const std::size_t at = b.begin_record(Opcode::kDataEnd);
    b.u<uint32_t>(data_crc_);
    b.end_record(at);
  }
  put(record_.data(), record_.size());
  // Summary: groups by opcode, then one Summary Offset per group, then the Footer.
  const uint64_t summary_start = offset_;
  std::vector<uint8_t> s;
  Bytes b(s);
  struct Group {
    Opcode op;
    uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](Opcode op, const auto& fill) {
    const std::size_t before = s.size();
    fill();
    if (s.size() != before) groups.push_back({op, summary_start + before, s.size() - before});
  };
  group(Opcode::kSchema, [&] {
    for (const McapSchema& x : schemas_) {
      const std::size_t at = b.begin_record(Opcode::kSchema);
      b.u<uint16_t>(x.id);
      b.str(x.name);
      b.str(x.encoding);
      b.str(x.data);
      b.end_record(at);
    }
  });
  group(Opcode::kChannel, [&] {
    for (const McapChannel& x : channels_) {
      const std::size_t at = b.begin_record(Opcode::kChannel);
      b.u<uint16_t>(x.id);
      b.u<uint16_t>(x.schema_id);
      b.str(x.topic);
      b.str(x.message_encoding);
      b.map(x.metadata);
      b.end_record(at);
    }
  });
  group(Opcode::kStatistics, [&] {
    const std::size_t at = b.begin_record(Opcode::kStatistics);
    b.u<uint64_t>(stats_.message_count);
    b.u<uint16_t>(stats_.schema_count);
    b.u<uint32_t>(stats_.channel_count);
    b.u<uint32_t>(0);  // attachments
    b.u<uint32_t>(0);  // metadata
    b.u<uint32_t>(stats_.chunk_count);
    b.u<uint64_t>(stats_.message_start_time);
    b.u<uint64_t>(stats_.message_end_time);
    const std::size_t m = b.begin_length32();
    for (const auto& [ch, n] : stats_.channel_message_counts) {
      b.u<uint16_t>(ch);
      b.u<uint64_t>(n);
    }
    b.end_length32(m);
    b.end_record(at);
  });
  group(Opcode::kChunkIndex, [&] {
    for (const ChunkIndexEntry& e : chunk_indexes_) {
      const std::size_t at = b.begin_record(Opcode::kChunkIndex);
      b.u<uint64_t>(e.start);
      b.u<uint64_t>(e.end);
      b.u<uint64_t>(e.offset);
      b.u<uint64_t>(e.length);
      const std::size_t m = b.begin_length32();
      for (const auto& [ch, off] : e.index_offsets) {
        b.u<uint16_t>(ch);
        b.u<uint64_t>(off);
      }
      b.end_length32(m);
      b.u<uint64_t>(e.index_length);
      b.str(to_string(options_.compression));
      b.u<uint64_t>(e.compressed);
      b.u<uint64_t>(e.uncompressed);
      b.end_record(at);
    }
  });
  const uint64_t summary_offset_start = summary_start + s.size();
  for (const Group& g : groups) {
    const std::size_t at = b.begin_record(Opcode::kSummaryOffset);
    b.u<uint8_t>(static_cast<uint8_t>(g.op));
    b.u<uint64_t>(g.start);
    b.u<uint64_t>(g.length);
    b.end_record(at);
  }
  b.u<uint8_t>(static_cast<uint8_t>(Opcode::kFooter));
  b.u<uint64_t>(20);
  b.u<uint64_t>(summary_start);
  b.u<uint64_t>(summary_offset_start);
  b.u<uint32_t>(crc32(s.data(), s.size()));
  b.raw(kMcapMagic, sizeof(kMcapMagic));
  put(s.data(), s.size());
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) throw McapError(McapErrc::kIo, std::string("cannot close the MCAP file: ") + std::strerror(errno));
}

}  // namespace cornfusion::recording
