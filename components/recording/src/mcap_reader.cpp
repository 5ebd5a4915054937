#include <cerrno>
#include <cstring>
#include <set>

#include "bytes.hpp"
#include "codec.hpp"
#include "cornfusion/recording/mcap.hpp"

namespace cornfusion::recording {
namespace {

using detail::Reader;

/// Chunks of other writers can be large, but not absurd: a bigger stated size is damage.
constexpr uint64_t kMaxChunkBytes = uint64_t{4} << 30;

class File {
 public:
  explicit File(const std::string& path) : f_(std::fopen(path.c_str(), "rb")) {
    if (!f_) throw McapError(McapErrc::kIo, "cannot open " + path + ": " + std::strerror(errno));
    if (std::fseek(f_, 0, SEEK_END) == 0) {
      const long n = std::ftell(f_);
      size_ = n > 0 ? static_cast<uint64_t>(n) : 0;
    }
    std::fseek(f_, 0, SEEK_SET);
  }
  ~File() { std::fclose(f_); }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  /// Reads up to n bytes; returns how many.
  std::size_t read(void* p, std::size_t n) {
    const std::size_t got = std::fread(p, 1, n, f_);
    pos_ += got;
    return got;
  }
  bool seek(uint64_t at) {
    if (std::fseek(f_, static_cast<long>(at), SEEK_SET) != 0) return false;
    pos_ = at;
    return true;
  }
  uint64_t size() const noexcept { return size_; }
  uint64_t pos() const noexcept { return pos_; }

 private:
  std::FILE* f_;
  uint64_t size_ = 0;
  uint64_t pos_ = 0;
};

class McapScan {
 public:
  McapScan(McapVisitor& v, const McapReadOptions& o, McapReadResult& r) : v_(v), o_(o), r_(r) {}

  void error(McapErrc code, const std::string& what) {
    ++r_.errors;
    v_.on_error(McapError(code, what));
  }

  void schema(Reader& in) {
    McapSchema s;
    s.id = in.u<uint16_t>();
    s.name = in.str();
    s.encoding = in.str();
    s.data = in.str();
    if (s.id == 0) return;  // invalid, ignored (spec)
    if (schemas_.insert(s.id).second) v_.on_schema(s);
  }

  void channel(Reader& in) {
    McapChannel c;
    c.id = in.u<uint16_t>();
    c.schema_id = in.u<uint16_t>();
    c.topic = in.str();
    c.message_encoding = in.str();
    c.metadata = in.map();
    if (c.schema_id != 0 && !schemas_.count(c.schema_id)) {
      error(McapErrc::kBadRecord, "channel " + std::to_string(c.id) + " (" + c.topic + ") refers to schema " +
                                      std::to_string(c.schema_id) + ", not defined before it");
    }
    if (channels_.insert(c.id).second) v_.on_channel(c);
  }

  void message(Reader& in) {
    McapMessage m;
    m.channel_id = in.u<uint16_t>();
    m.sequence = in.u<uint32_t>();
    m.log_time = in.u<uint64_t>();
    m.publish_time = in.u<uint64_t>();
    m.size = in.left();
    m.data = in.take(m.size);
    if (!channels_.count(m.channel_id)) {
      error(McapErrc::kUnknownChannel, "message on channel " + std::to_string(m.channel_id) + ", never defined before it");
      return;
    }
    v_.on_message(m);
  }

  void chunk(Reader& in, uint64_t offset) {
    McapChunkInfo c;
    c.offset = offset;
    c.message_start_time = in.u<uint64_t>();
    c.message_end_time = in.u<uint64_t>();
    c.uncompressed_size = in.u<uint64_t>();
    const uint32_t crc = in.u<uint32_t>();
    c.compression = in.str();
    c.compressed_size = in.u<uint64_t>();
    if (c.compressed_size > in.left()) throw McapError(McapErrc::kBadRecord, "chunk: records run past the end of the record");
    const uint8_t* data = in.take(static_cast<std::size_t>(c.compressed_size));
    v_.on_chunk(c);
    const std::string where = "chunk at byte " + std::to_string(offset);
    Compression comp;
    try {
      comp = parse_compression(c.compression);
    } catch (const std::invalid_argument&) {
      error(McapErrc::kUnsupported, where + ": compression '" + c.compression + "' is not supported (zstd, lz4, none); skipped");
      return;
    }
    if (c.uncompressed_size > kMaxChunkBytes) {
      error(McapErrc::kBadRecord, where + ": states " + std::to_string(c.uncompressed_size) + " uncompressed bytes; skipped");
      return;
    }
    try {
      detail::decompress(comp, data, static_cast<std::size_t>(c.compressed_size),
                         static_cast<std::size_t>(c.uncompressed_size), plain_);
    } catch (const McapError& e) {
      error(e.code(), where + ": " + e.what() + "; skipped");
      return;
    }
    if (o_.validate_crcs && crc != 0 && crc32(plain_.data(), plain_.size()) != crc) {
      error(McapErrc::kCrcMismatch, where + ": CRC of the records differs from the chunk's; skipped");
      return;
    }
    // The chunk's records (Schema, Channel, Message; anything else is skipped).
    Reader rec(plain_.data(), plain_.size(), "chunk");
    try {
      while (!rec.done() && !stopped()) {
        const auto op = static_cast<Opcode>(rec.u<uint8_t>());
        const uint64_t len = rec.u<uint64_t>();
        if (len > rec.left()) throw McapError(McapErrc::kBadRecord, "a record inside runs past the end of the chunk");
        Reader body(rec.take(static_cast<std::size_t>(len)), static_cast<std::size_t>(len), "chunked");
        try {
          if (op == Opcode::kSchema) {
            schema(body);
          } else if (op == Opcode::kChannel) {
            channel(body);
          } else if (op == Opcode::kMessage) {
            message(body);
          } else {
            ++r_.unknown_records;
          }
        } catch (const McapError& e) {
          error(e.code(), where + ": " + e.what());
        }
      }
    } catch (const McapError& e) {
      error(e.code(), where + ": " + e.what() + "; the rest of the chunk is skipped");
    }
  }

  void attachment(Reader& in, const uint8_t* begin) {
    McapAttachment a;
    a.log_time = in.u<uint64_t>();
    a.create_time = in.u<uint64_t>();
    a.name = in.str();
    a.media_type = in.str();
    const uint64_t n = in.u<uint64_t>();
    if (n > in.left()) throw McapError(McapErrc::kBadRecord, "attachment: data runs past the end of the record");
    in.take(static_cast<std::size_t>(n));
    a.size = static_cast<std::size_t>(n);
    const std::size_t covered = static_cast<std::size_t>(in.pos() - begin);
    const uint32_t crc = in.u<uint32_t>();
    if (o_.validate_crcs && crc != 0 && crc32(begin, covered) != crc) {
      error(McapErrc::kCrcMismatch, "attachment " + a.name + ": CRC differs");
      return;
    }
    v_.on_attachment(a);
  }

  void statistics(Reader& in) {
    McapStatistics s;
    s.message_count = in.u<uint64_t>();
    s.schema_count = in.u<uint16_t>();
    s.channel_count = in.u<uint32_t>();
    s.attachment_count = in.u<uint32_t>();
    s.metadata_count = in.u<uint32_t>();
    s.chunk_count = in.u<uint32_t>();
    s.message_start_time = in.u<uint64_t>();
    s.message_end_time = in.u<uint64_t>();
    Reader m = in.sub32();
    while (!m.done()) {
      const uint16_t ch = m.u<uint16_t>();
      s.channel_message_counts[ch] = m.u<uint64_t>();
    }
    v_.on_statistics(s);
  }

  bool stopped() {
    if (!r_.stopped && v_.stop_requested()) r_.stopped = true;
    return r_.stopped;
  }

 private:
  McapVisitor& v_;
  const McapReadOptions& o_;
  McapReadResult& r_;
  std::set<uint16_t> schemas_;
  std::set<uint16_t> channels_;
  std::vector<uint8_t> plain_;
};

class ChannelCollector : public McapVisitor {
 public:
  explicit ChannelCollector(McapChannels& out) : out_(out) {}
  void on_schema(const McapSchema& s) override { out_.schemas[s.id] = s; }
  void on_channel(const McapChannel& c) override { out_.channels[c.id] = c; }

 private:
  McapChannels& out_;
};

/// Schemas and channels from the summary section; false if there is none or it does not parse.
bool summary_channels(const std::string& path, McapChannels& out) {
  File f(path);
  constexpr uint64_t kFooterBytes = 1 + 8 + 20 + 8;  // Footer record + trailing magic
  if (f.size() < 8 + kFooterBytes) return false;
  const uint64_t footer_at = f.size() - kFooterBytes;
  uint8_t footer[kFooterBytes];
  if (!f.seek(footer_at) || f.read(footer, kFooterBytes) != kFooterBytes) return false;
  uint64_t len = 0;
  uint64_t summary_start = 0;
  std::memcpy(&len, footer + 1, 8);
  std::memcpy(&summary_start, footer + 9, 8);
  if (footer[0] != static_cast<uint8_t>(Opcode::kFooter) || len != 20 ||
      std::memcmp(footer + 29, kMcapMagic, 8) != 0 || summary_start < 8 || summary_start >= footer_at) {
    return false;
  }
  std::vector<uint8_t> summary(static_cast<std::size_t>(footer_at - summary_start));
  if (!f.seek(summary_start) || f.read(summary.data(), summary.size()) != summary.size()) return false;
  McapChannels found;
  try {
    Reader in(summary.data(), summary.size(), "summary");
    while (!in.done()) {
      const auto op = static_cast<Opcode>(in.u<uint8_t>());
      const uint64_t n = in.u<uint64_t>();
      if (n > in.left()) return false;
      Reader body(in.take(static_cast<std::size_t>(n)), static_cast<std::size_t>(n), "summary");
      if (op == Opcode::kSchema) {
        McapSchema s;
        s.id = body.u<uint16_t>();
        s.name = body.str();
        s.encoding = body.str();
        s.data = body.str();
        if (s.id != 0) found.schemas[s.id] = std::move(s);
      } else if (op == Opcode::kChannel) {
        McapChannel c;
        c.id = body.u<uint16_t>();
        c.schema_id = body.u<uint16_t>();
        c.topic = body.str();
        c.message_encoding = body.str();
        c.metadata = body.map();
        found.channels[c.id] = std::move(c);
      }
    }
  } catch (const McapError&) {
    return false;
  }
  if (found.channels.empty()) return false;  // a summary without channels (allowed): scan instead
  found.from_summary = true;
  out = std::move(found);
  return true;
}

}  // namespace

McapChannels read_mcap_channels(const std::string& path) {
  McapChannels out;
  if (summary_channels(path, out)) return out;
  ChannelCollector v(out);
  read_mcap(path, v);
  return out;
}

McapReadResult read_mcap(const std::string& path, McapVisitor& visitor, const McapReadOptions& options) {
  McapReadResult r;
  File f(path);
  r.file_size = f.size();
  char magic[8];
  if (f.read(magic, 8) != 8 || std::memcmp(magic, kMcapMagic, 8) != 0) {
    throw McapError(McapErrc::kNotMcap, path + " is not an MCAP file (no MCAP magic at its start)");
  }
  McapScan scan(visitor, options, r);
  uint32_t data_crc = crc32(magic, 8);
  uint32_t summary_crc = 0;
  uint64_t data_end_at = 0;  // file offset just after Data End
  bool in_summary = false;
  bool first = true;
  std::vector<uint8_t> body;
  while (!scan.stopped()) {
    const uint64_t offset = f.pos();
    uint8_t head[9];
    const std::size_t got = f.read(head, 9);
    if (got < 9) {
      r.truncated = true;  // no Footer: the file was cut (a crash, a kill) or is still being written
      if (got > 0) scan.error(McapErrc::kTruncated, "the file ends inside a record header at byte " + std::to_string(offset));
      break;
    }
    const auto op = static_cast<Opcode>(head[0]);
    uint64_t len = 0;
    std::memcpy(&len, head + 1, 8);
    if (len > f.size() - f.pos()) {
      r.truncated = true;
      scan.error(McapErrc::kTruncated, "the file ends inside a record (opcode " + std::to_string(head[0]) + ", " +
                                           std::to_string(len) + " bytes at byte " + std::to_string(offset) +
                                           "); read up to the last complete record");
      break;
    }
    body.resize(static_cast<std::size_t>(len));
    if (f.read(body.data(), body.size()) != body.size()) {
      r.truncated = true;
      scan.error(McapErrc::kIo, "read error at byte " + std::to_string(offset));
      break;
    }
    if (!in_summary && op != Opcode::kDataEnd && options.validate_crcs) {
      data_crc = crc32(head, 9, data_crc);
      data_crc = crc32(body.data(), body.size(), data_crc);
    }
    if (in_summary && op != Opcode::kFooter) {
      summary_crc = crc32(head, 9, summary_crc);
      summary_crc = crc32(body.data(), body.size(), summary_crc);
    }
    Reader in(body.data(), body.size(), "MCAP");
    try {
      if (first && op != Opcode::kHeader) scan.error(McapErrc::kBadRecord, "the first record is not a Header");
      first = false;
      switch (op) {
        case Opcode::kHeader:
          r.profile = in.str();
          r.library = in.str();
          visitor.on_header(r.profile, r.library);
          break;
        case Opcode::kSchema: scan.schema(in); break;
        case Opcode::kChannel: scan.channel(in); break;
        case Opcode::kMessage: scan.message(in); break;
        case Opcode::kChunk: scan.chunk(in, offset); break;
        case Opcode::kAttachment: scan.attachment(in, body.data()); break;
        case Opcode::kMetadata: {
          McapMetadata m;
          m.name = in.str();
          m.metadata = in.map();
          visitor.on_metadata(m);
          break;
        }
        case Opcode::kStatistics: scan.statistics(in); break;
        case Opcode::kDataEnd: {
          const uint32_t crc = in.u<uint32_t>();
          r.has_data_end = true;
          in_summary = true;
          data_end_at = f.pos();
          if (options.validate_crcs && crc != 0 && crc != data_crc) {
            scan.error(McapErrc::kCrcMismatch, "the data section's CRC differs from the one in Data End");
          }
          break;
        }
        case Opcode::kFooter: {
          const uint64_t summary_start = in.u<uint64_t>();
          const uint64_t summary_offset_start = in.u<uint64_t>();
          const uint32_t crc = in.u<uint32_t>();
          static_cast<void>(summary_offset_start);
          r.has_summary = summary_start != 0;
          if (options.validate_crcs && crc != 0 && summary_start != 0 && summary_start == data_end_at) {
            summary_crc = crc32(head, 9, summary_crc);
            summary_crc = crc32(body.data(), 16, summary_crc);
            if (summary_crc != crc) scan.error(McapErrc::kCrcMismatch, "the summary's CRC differs from the one in the Footer");
          }
          char tail[8];
          if (f.read(tail, 8) != 8 || std::memcmp(tail, kMcapMagic, 8) != 0) {
            scan.error(McapErrc::kBadRecord, "no MCAP magic after the Footer");
          }
          return r;
        }
        case Opcode::kMessageIndex:
        case Opcode::kChunkIndex:
        case Opcode::kAttachmentIndex:
        case Opcode::kMetadataIndex:
        case Opcode::kSummaryOffset:
          break;  // indexes: a linear reader does not need them
        default:
          ++r.unknown_records;  // opcodes we do not know are skipped (spec)
      }
    } catch (const McapError& e) {
      scan.error(e.code(), "record at byte " + std::to_string(offset) + ": " + e.what());
    }
  }
  return r;
}

}  // namespace cornfusion::recording
