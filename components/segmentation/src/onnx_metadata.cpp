#include "cornfusion/segmentation/onnx_metadata.hpp"

#include <cctype>
#include <cstdint>
#include <fstream>
#include <stdexcept>

namespace cornfusion::segmentation {
namespace {

/// A protobuf wire-format reader over [pos, end) of a byte string (no copies, bounds-checked).
class Reader {
 public:
  Reader(const std::string& bytes, std::size_t begin, std::size_t end) : b_(bytes), pos_(begin), end_(end) {}
  bool done() const { return pos_ >= end_; }

  uint64_t varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (pos_ >= end_) throw std::invalid_argument("truncated varint");
      const auto byte = static_cast<uint8_t>(b_[pos_++]);
      v |= static_cast<uint64_t>(byte & 0x7f) << shift;
      if ((byte & 0x80) == 0) return v;
    }
    throw std::invalid_argument("varint longer than 10 bytes");
  }

  /// [begin, end) of a length-delimited field's payload; advances past it.
  std::pair<std::size_t, std::size_t> bytes() {
    const uint64_t n = varint();
    if (n > end_ - pos_) throw std::invalid_argument("length-delimited field runs past its message");
    const std::size_t begin = pos_;
    pos_ += static_cast<std::size_t>(n);
    return {begin, pos_};
  }

  void skip(uint32_t wire_type) {
    switch (wire_type) {
      case 0: varint(); return;
      case 1: advance(8); return;
      case 2: bytes(); return;
      case 5: advance(4); return;
      default: throw std::invalid_argument("unsupported protobuf wire type " + std::to_string(wire_type));
    }
  }

 private:
  void advance(std::size_t n) {
    if (n > end_ - pos_) throw std::invalid_argument("fixed-size field runs past its message");
    pos_ += n;
  }
  const std::string& b_;
  std::size_t pos_;
  std::size_t end_;
};

constexpr uint64_t kMetadataProps = 14;  // ModelProto.metadata_props (StringStringEntryProto)
constexpr uint64_t kEntryKey = 1;
constexpr uint64_t kEntryValue = 2;

}  // namespace

std::map<std::string, std::string> parse_onnx_metadata(const std::string& bytes) {
  std::map<std::string, std::string> out;
  Reader r(bytes, 0, bytes.size());
  while (!r.done()) {
    const uint64_t tag = r.varint();
    const uint64_t field = tag >> 3;
    const auto wire = static_cast<uint32_t>(tag & 7);
    if (field == kMetadataProps && wire == 2) {
      const auto [b, e] = r.bytes();
      Reader entry(bytes, b, e);
      std::string key, value;
      while (!entry.done()) {
        const uint64_t t = entry.varint();
        const auto w = static_cast<uint32_t>(t & 7);
        if ((t >> 3) == kEntryKey && w == 2) {
          const auto [kb, ke] = entry.bytes();
          key = bytes.substr(kb, ke - kb);
        } else if ((t >> 3) == kEntryValue && w == 2) {
          const auto [vb, ve] = entry.bytes();
          value = bytes.substr(vb, ve - vb);
        } else {
          entry.skip(w);
        }
      }
      out[key] = value;
    } else {
      r.skip(wire);
    }
  }
  return out;
}

std::map<std::string, std::string> read_onnx_metadata(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument("cannot read '" + path + "'");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size < 0) throw std::invalid_argument("cannot read '" + path + "'");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  if (size > 0 && !in.read(&bytes[0], size)) throw std::invalid_argument("cannot read '" + path + "'");
  try {
    return parse_onnx_metadata(bytes);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("'" + path + "' is no ONNX model: " + e.what());
  }
}

std::vector<std::string> parse_class_names(const std::string& s) {
  std::vector<std::pair<long, std::string>> entries;
  std::size_t i = 0;
  const auto ws = [&] {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  };
  const auto fail = [&](const std::string& why) -> std::invalid_argument {
    return std::invalid_argument("class names: " + why + " at offset " + std::to_string(i));
  };
  ws();
  if (i == s.size()) return {};
  if (s[i] != '{') throw fail("expected '{'");
  ++i;
  ws();
  if (i < s.size() && s[i] == '}') return {};
  for (;;) {
    ws();
    const std::size_t digits = i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
    if (i == digits || i - digits > 9) throw fail("expected a class index");
    const long index = std::stol(s.substr(digits, i - digits));
    ws();
    if (i >= s.size() || s[i] != ':') throw fail("expected ':'");
    ++i;
    ws();
    if (i >= s.size() || (s[i] != '\'' && s[i] != '"')) throw fail("expected a quoted name");
    const char quote = s[i++];
    std::string name;
    while (i < s.size() && s[i] != quote) {
      if (s[i] == '\\' && i + 1 < s.size()) name += s[i++];
      name += s[i++];
    }
    if (i >= s.size()) throw fail("unterminated name");
    ++i;
    entries.emplace_back(index, std::move(name));
    ws();
    if (i < s.size() && s[i] == ',') {
      ++i;
      ws();
      if (i < s.size() && s[i] == '}') break;  // trailing comma
      continue;
    }
    if (i < s.size() && s[i] == '}') break;
    throw fail("expected ',' or '}'");
  }
  std::vector<std::string> names(entries.size());
  std::vector<bool> seen(entries.size(), false);
  for (auto& [index, name] : entries) {
    if (index < 0 || static_cast<std::size_t>(index) >= names.size() || seen[static_cast<std::size_t>(index)]) {
      throw std::invalid_argument("class names: indices must be 0.." + std::to_string(names.size() - 1) +
                                  ", each once (got " + std::to_string(index) + ")");
    }
    seen[static_cast<std::size_t>(index)] = true;
    names[static_cast<std::size_t>(index)] = std::move(name);
  }
  return names;
}

int parse_imgsz(const std::string& v) {
  std::vector<long> n;
  std::size_t i = 0;
  while (i < v.size()) {
    if (std::isdigit(static_cast<unsigned char>(v[i]))) {
      const std::size_t b = i;
      while (i < v.size() && std::isdigit(static_cast<unsigned char>(v[i]))) ++i;
      if (i - b > 6) return 0;
      n.push_back(std::stol(v.substr(b, i - b)));
    } else {
      ++i;
    }
  }
  if (n.size() == 1) return static_cast<int>(n[0]);
  if (n.size() == 2 && n[0] == n[1]) return static_cast<int>(n[0]);
  return 0;
}

}  // namespace cornfusion::segmentation
