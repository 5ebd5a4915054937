#include "codec.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <memory>
#include <string>

namespace cornfusion::recording::detail {

void compress(Compression c, int level, const uint8_t* data, std::size_t size, std::vector<uint8_t>& out) {
  if (c == Compression::kZstd) {
    out.resize(ZSTD_compressBound(size));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), data, size, level);
    if (ZSTD_isError(n)) throw McapError(McapErrc::kIo, std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
    out.resize(n);
  } else if (c == Compression::kLz4) {
    LZ4F_preferences_t prefs{};
    prefs.compressionLevel = level;
    prefs.frameInfo.contentSize = size;
    out.resize(LZ4F_compressFrameBound(size, &prefs));
    const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), data, size, &prefs);
    if (LZ4F_isError(n)) throw McapError(McapErrc::kIo, std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
    out.resize(n);
  } else {
    out.assign(data, data + size);
  }
}

void decompress(Compression c, const uint8_t* data, std::size_t size, std::size_t uncompressed_size,
                std::vector<uint8_t>& out) {
  out.resize(uncompressed_size);
  if (c == Compression::kZstd) {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), data, size);
    if (ZSTD_isError(n)) {
      throw McapError(McapErrc::kDecompress, std::string("zstd chunk does not decompress: ") + ZSTD_getErrorName(n));
    }
    if (n != uncompressed_size) {
      throw McapError(McapErrc::kDecompress, "zstd chunk decompresses to " + std::to_string(n) + " bytes, not the " +
                                                 std::to_string(uncompressed_size) + " its record states");
    }
  } else if (c == Compression::kLz4) {
    LZ4F_dctx* raw = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) {
      throw McapError(McapErrc::kDecompress, "lz4: no decompression context");
    }
    const std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> ctx(raw, &LZ4F_freeDecompressionContext);
    std::size_t in_pos = 0;
    std::size_t out_pos = 0;
    while (in_pos < size) {
      std::size_t in_n = size - in_pos;
      std::size_t out_n = out.size() - out_pos;
      const std::size_t r = LZ4F_decompress(ctx.get(), out.data() + out_pos, &out_n, data + in_pos, &in_n, nullptr);
      if (LZ4F_isError(r)) {
        throw McapError(McapErrc::kDecompress, std::string("lz4 chunk does not decompress: ") + LZ4F_getErrorName(r));
      }
      in_pos += in_n;
      out_pos += out_n;
      if (r == 0) break;  // frame complete
      if (in_n == 0 && out_n == 0) {
        throw McapError(McapErrc::kDecompress, "lz4 chunk decompresses to more than the " +
                                                   std::to_string(uncompressed_size) + " bytes its record states");
      }
    }
    if (out_pos != uncompressed_size) {
      throw McapError(McapErrc::kDecompress, "lz4 chunk decompresses to " + std::to_string(out_pos) + " bytes, not the " +
                                                 std::to_string(uncompressed_size) + " its record states");
    }
  } else {
    if (size != uncompressed_size) {
      throw McapError(McapErrc::kDecompress, "uncompressed chunk of " + std::to_string(size) + " bytes states " +
                                                 std::to_string(uncompressed_size));
    }
    std::copy(data, data + size, out.begin());
  }
}

}  // namespace cornfusion::recording::detail
