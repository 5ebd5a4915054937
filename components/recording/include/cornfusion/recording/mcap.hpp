// MCAP files (https://mcap.dev/spec, major version 0): the records, a chunked writer with message
// indexes, summary and CRCs, and a reader for any valid file that recovers truncated ones.
// Plain library: no DDS, no runtime. Written from the specification; docs/recording.md has the layout.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace cornfusion::recording {

/// The 8 bytes every MCAP file starts and ends with.
inline constexpr char kMcapMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

/// Record opcodes of the specification.
enum class Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// What went wrong; a component turns it into the diagnostic counter of the same name.
enum class McapErrc {
  kIo,            ///< "io_error": open, read or write failed
  kNotMcap,       ///< "not_mcap": no MCAP magic at the start
  kTruncated,     ///< "truncated": the file ends inside a record (recovered up to the last complete one)
  kBadRecord,     ///< "bad_record": a record whose fields do not fit its length, or another violation
  kCrcMismatch,   ///< "crc_mismatch": a chunk, attachment, data section or summary CRC differs
  kDecompress,    ///< "decompress_failed": a chunk that does not decompress to its stated size
  kUnsupported,   ///< "unsupported_compression": a chunk compression we do not know
  kUnknownChannel,///< "unknown_channel": a message on a channel never defined before it
};
/// The counter name of `code` (see McapErrc).
const char* to_counter(McapErrc code);

class McapError : public std::runtime_error {
 public:
  McapError(McapErrc code, const std::string& what) : std::runtime_error(what), code_(code) {}
  McapErrc code() const noexcept { return code_; }

 private:
  McapErrc code_;
};

enum class Compression { kNone, kZstd, kLz4 };
/// "" (none), "zstd", "lz4": the names the specification's registry uses.
const char* to_string(Compression c);
/// "none" or "" -> kNone, "zstd", "lz4". @throws std::invalid_argument for another name.
Compression parse_compression(const std::string& name);

struct McapSchema {
  uint16_t id = 0;
  std::string name;      ///< e.g. "sensor_msgs/msg/PointCloud2"
  std::string encoding;  ///< e.g. "ros2msg"; empty = no schema
  std::string data;      ///< the schema text or bytes
};

struct McapChannel {
  uint16_t id = 0;
  uint16_t schema_id = 0;  ///< 0 = schemaless
  std::string topic;
  std::string message_encoding;  ///< e.g. "cdr"
  std::map<std::string, std::string> metadata;
};

/// One message; `data` points into the reader's buffer and is valid during the callback only.
struct McapMessage {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0;      ///< ns
  uint64_t publish_time = 0;  ///< ns
  const uint8_t* data = nullptr;
  std::size_t size = 0;
};

struct McapAttachment {
  uint64_t log_time = 0;
  uint64_t create_time = 0;
  std::string name;
  std::string media_type;
  std::size_t size = 0;  ///< bytes of data (the data itself is not kept)
};

struct McapMetadata {
  std::string name;
  std::map<std::string, std::string> metadata;
};

/// A chunk as read: where it is, how it is compressed.
struct McapChunkInfo {
  uint64_t offset = 0;  ///< of the chunk record in the file
  uint64_t message_start_time = 0;
  uint64_t message_end_time = 0;
  std::string compression;
  uint64_t compressed_size = 0;
  uint64_t uncompressed_size = 0;
};

struct McapStatistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0;
  uint32_t attachment_count = 0;
  uint32_t metadata_count = 0;
  uint32_t chunk_count = 0;
  uint64_t message_start_time = 0;
  uint64_t message_end_time = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};

// ---- writer ---------------------------------------------------------------------------------------

struct McapWriterOptions {
  std::string profile = "ros2";           ///< header profile
  std::string library = "cornfusion";     ///< header library
  Compression compression = Compression::kZstd;
  int compression_level = 1;              ///< zstd level (1 = fast); lz4: 0 = default
  std::size_t chunk_size = 4u << 20;      ///< [bytes] uncompressed records per chunk before it is written
};

/// Writes an MCAP file: Header; Schema and Channel records in the data section as they are added; messages
/// in chunks (compressed, CRC'd), each followed by its Message Index records, written and flushed to the
/// OS as a whole, so a crash or kill loses at most the chunk being filled; at close() Data End (data
/// section CRC), the summary (schemas, channels, statistics, chunk indexes), summary offsets and Footer.
/// Not thread-safe: one writer per thread, or a lock around it.
class McapWriter {
 public:
  /// Creates (truncates) `path` and writes magic and Header. @throws McapError(kIo).
  McapWriter(const std::string& path, McapWriterOptions options = {});
  /// close(), errors swallowed.
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// A new schema id (1, 2, ...). @throws McapError(kIo); std::logic_error after close().
  uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  /// A new channel id (1, 2, ...). @pre schema_id is 0 or returned by add_schema. @throws as add_schema.
  uint16_t add_channel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                       const std::map<std::string, std::string>& metadata = {});
  /// Appends a message (sequence: the channel's own counter, 0, 1, ...). Writes the chunk when it is full.
  /// @pre channel_id returned by add_channel. @throws std::invalid_argument for an unknown channel,
  /// McapError(kIo) when the chunk cannot be written.
  void write(uint16_t channel_id, uint64_t log_time, uint64_t publish_time, const uint8_t* data, std::size_t size);
  /// Writes the chunk being filled now (if any) and flushes. @throws McapError(kIo).
  void flush();
  /// Writes the last chunk, Data End, summary and Footer; closes the file. Idempotent. @throws McapError(kIo).
  void close();

  bool is_open() const noexcept { return file_ != nullptr; }
  uint64_t messages() const noexcept { return stats_.message_count; }
  /// Bytes written to the file so far (chunk being filled not included).
  uint64_t bytes_written() const noexcept { return offset_; }

 private:
  struct ChunkIndexEntry {
    uint64_t start = 0, end = 0, offset = 0, length = 0, index_length = 0, compressed = 0, uncompressed = 0;
    std::map<uint16_t, uint64_t> index_offsets;
  };
  void put(const void* data, std::size_t size);  // to the file, CRCs and offset updated
  void write_chunk();
  void finish();  // close() without the error handling
  void check_open() const;

  McapWriterOptions options_;
  std::FILE* file_ = nullptr;
  uint64_t offset_ = 0;
  uint32_t data_crc_ = 0;  // running CRC32 state of the data section (magic included)
  std::vector<McapSchema> schemas_;
  std::vector<McapChannel> channels_;
  std::vector<uint32_t> sequences_;
  std::vector<uint8_t> chunk_;  // uncompressed records of the chunk being filled
  std::vector<uint8_t> compressed_;
  std::vector<uint8_t> record_;
  uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // channel -> (time, offset)
  std::vector<ChunkIndexEntry> chunk_indexes_;
  McapStatistics stats_;
};

// ---- reader ---------------------------------------------------------------------------------------

/// What the reader reports, in file order. Default implementations ignore everything.
class McapVisitor {
 public:
  virtual ~McapVisitor() = default;
  virtual void on_header(const std::string& /*profile*/, const std::string& /*library*/) {}
  virtual void on_schema(const McapSchema& /*schema*/) {}
  virtual void on_channel(const McapChannel& /*channel*/) {}
  /// A message whose channel is known (messages on unknown channels are errors, not reported here).
  virtual void on_message(const McapMessage& /*message*/) {}
  virtual void on_chunk(const McapChunkInfo& /*chunk*/) {}
  virtual void on_attachment(const McapAttachment& /*attachment*/) {}
  virtual void on_metadata(const McapMetadata& /*metadata*/) {}
  /// The Statistics record of the summary section, if there is one.
  virtual void on_statistics(const McapStatistics& /*statistics*/) {}
  /// A problem the reader stepped over (reading goes on with the next record or chunk).
  virtual void on_error(const McapError& /*error*/) {}
  /// Return true to stop reading (e.g. the player shutting down).
  virtual bool stop_requested() { return false; }
};

struct McapReadOptions {
  bool validate_crcs = true;  ///< chunk, attachment, data section and summary CRCs (when not 0)
};

struct McapReadResult {
  std::string profile;
  std::string library;
  bool truncated = false;     ///< the file ended early: everything up to the last complete record was read
  bool has_data_end = false;
  bool has_summary = false;
  bool stopped = false;       ///< the visitor asked to stop
  uint64_t errors = 0;        ///< on_error calls
  uint64_t unknown_records = 0;  ///< records with an opcode we do not know (skipped, as the spec says)
  uint64_t file_size = 0;
};

/// Reads `path` from start to end, record by record, chunks decompressed, reporting to `visitor`.
/// Any valid MCAP file: chunked or not, any mix of compressions we know (zstd, lz4, none), with or without
/// summary, indexes, attachments, metadata, schemaless channels. Damage is stepped over: a chunk with a
/// bad CRC or that does not decompress, a malformed record, a message on an unknown channel are reported
/// by on_error and skipped; a file cut short ends the reading at the last complete record (truncated).
/// An empty file or one without the magic: McapError(kNotMcap). @throws McapError(kIo) if it cannot be opened.
McapReadResult read_mcap(const std::string& path, McapVisitor& visitor, const McapReadOptions& options = {});

/// The schemas and channels of a file, by id.
struct McapChannels {
  std::map<uint16_t, McapSchema> schemas;
  std::map<uint16_t, McapChannel> channels;
  bool from_summary = false;  ///< read from the summary section (else from a scan of the whole file)
};
/// From the summary section when the Footer points to one (fast), else by reading the whole file (other
/// writers' files without summary, truncated recordings). @throws as read_mcap.
McapChannels read_mcap_channels(const std::string& path);

// ---- info ---------------------------------------------------------------------------------------

struct McapTopicInfo {
  uint16_t channel_id = 0;
  std::string topic;
  std::string schema_name;  ///< the type; empty for schemaless channels
  std::string schema_encoding;
  std::string message_encoding;
  uint64_t messages = 0;
};

/// What `corn bag info` prints: gathered by reading the whole file (summary or not).
struct McapInfo {
  McapReadResult read;
  uint64_t messages = 0;
  uint64_t start_time = 0, end_time = 0;  ///< log times, ns (0 when there are no messages)
  uint64_t chunks = 0;
  std::map<std::string, uint64_t> chunk_compressions;  ///< "zstd" -> n, "" (none) -> n
  uint64_t attachments = 0;
  uint64_t metadata = 0;
  std::vector<McapTopicInfo> topics;  ///< by channel id
  std::vector<std::string> errors;    ///< what on_error reported
  bool has_statistics = false;
  McapStatistics statistics;          ///< the file's own Statistics record, if any
};
/// Reads `path` and summarises it. @throws as read_mcap.
McapInfo mcap_info(const std::string& path);
/// The text of `corn bag info`: profile, library, duration, `messages: N`, chunks and compression,
/// then one line per topic (type, count, encoding).
std::string format_info(const std::string& path, const McapInfo& info);

// ---- CRC ------------------------------------------------------------------------------------------

/// CRC-32 (ISO-HDLC, the zlib / MCAP one) of `size` bytes, continuing from `crc` (0 to start).
uint32_t crc32(const void* data, std::size_t size, uint32_t crc = 0);

}  // namespace cornfusion::recording
