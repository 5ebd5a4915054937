// Little-endian field encoding of MCAP records (spec "Serialization"): integers, String, Bytes, Map,
// Array; a bounds-checked reader that throws McapError(kBadRecord) instead of reading past a record.
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "cornfusion/recording/mcap.hpp"

namespace cornfusion::recording::detail {

class Bytes {
 public:
  explicit Bytes(std::vector<uint8_t>& out) : out_(out) {}
  template <typename T>
  void u(T v) {  // unsigned little-endian (host is little-endian)
    const std::size_t n = out_.size();
    out_.resize(n + sizeof(T));
    std::memcpy(out_.data() + n, &v, sizeof(T));
  }
  void raw(const void* p, std::size_t size) {
    const auto* b = static_cast<const uint8_t*>(p);
    out_.insert(out_.end(), b, b + size);
  }
  void str(const std::string& s) {
    u<uint32_t>(static_cast<uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  void map(const std::map<std::string, std::string>& m) {
    const std::size_t at = begin_length32();
    for (const auto& [k, v] : m) {
      str(k);
      str(v);
    }
    end_length32(at);
  }
  /// Reserves a uint32 byte length; end_length32 fills it in.
  std::size_t begin_length32() {
    const std::size_t at = out_.size();
    u<uint32_t>(0);
    return at;
  }
  void end_length32(std::size_t at) {
    const auto n = static_cast<uint32_t>(out_.size() - at - 4);
    std::memcpy(out_.data() + at, &n, 4);
  }
  /// Starts a record: opcode and a uint64 length to fill in with end_record.
  std::size_t begin_record(Opcode op) {
    u<uint8_t>(static_cast<uint8_t>(op));
    const std::size_t at = out_.size();
    u<uint64_t>(0);
    return at;
  }
  void end_record(std::size_t at) {
    const uint64_t n = out_.size() - at - 8;
    std::memcpy(out_.data() + at, &n, 8);
  }

 private:
  std::vector<uint8_t>& out_;
};

class Reader {
 public:
  Reader(const uint8_t* data, std::size_t size, const char* what) : p_(data), end_(data + size), what_(what) {}
  template <typename T>
  T u() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  std::string str() {
    const uint32_t n = u<uint32_t>();
    need(n);
    std::string s(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return s;
  }
  std::map<std::string, std::string> map() {
    const uint32_t n = u<uint32_t>();
    need(n);
    Reader inner(p_, n, what_);
    p_ += n;
    std::map<std::string, std::string> m;
    while (!inner.done()) {
      std::string k = inner.str();
      m[k] = inner.str();
    }
    return m;
  }
  /// A uint32-prefixed span.
  Reader sub32() {
    const uint32_t n = u<uint32_t>();
    need(n);
    Reader inner(p_, n, what_);
    p_ += n;
    return inner;
  }
  const uint8_t* take(std::size_t n) {
    need(n);
    const uint8_t* at = p_;
    p_ += n;
    return at;
  }
  std::size_t left() const noexcept { return static_cast<std::size_t>(end_ - p_); }
  bool done() const noexcept { return p_ == end_; }
  const uint8_t* pos() const noexcept { return p_; }

 private:
  void need(std::size_t n) const {
    if (static_cast<std::size_t>(end_ - p_) < n) {
      throw McapError(McapErrc::kBadRecord, std::string(what_) + " record: a field runs past the end of the record");
    }
  }
  const uint8_t* p_;
  const uint8_t* end_;
  const char* what_;
};

}  // namespace cornfusion::recording::detail
