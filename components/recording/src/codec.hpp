// Chunk compression: zstd (frame) and LZ4 (frame format), as MCAP's registry defines them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cornfusion/recording/mcap.hpp"

namespace cornfusion::recording::detail {

/// Compresses `size` bytes into `out` (resized). @throws McapError(kIo) if the library fails.
void compress(Compression c, int level, const uint8_t* data, std::size_t size, std::vector<uint8_t>& out);
/// Decompresses into exactly `uncompressed_size` bytes of `out` (resized).
/// @throws McapError(kDecompress) for data that does not decompress to that size.
void decompress(Compression c, const uint8_t* data, std::size_t size, std::size_t uncompressed_size,
                std::vector<uint8_t>& out);

}  // namespace cornfusion::recording::detail
