// A fast PNG writer for big renders: rows filtered ("Sub") and deflated in parallel strips
// that form one zlib stream (strips end on a sync flush, as pigz does), so a 6000 x 4000
// image encodes on every core. Output is a standard 8-bit RGB PNG any reader opens.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/image.h"
#include "core/json_io.h"

namespace offsite {

struct PngOptions {
  // "fast": our own Huffman-only coder (one dynamic block per strip; about 4x faster than
  // zlib and ~10 % larger than zlib's best fast setting on rendered images); or a zlib
  // strategy "default" | "filtered" | "rle" | "huffman" at compression_level.
  std::string strategy = "fast";
  int compression_level = 1;      // zlib level 0 (store) .. 9 (smallest); zlib strategies only
  int strip_rows = 128;           // rows per parallel strip (>= 1)
  bool Check() const;
};

// zlib's Adler-32 checksum of n bytes continued from `adler` (1 to start): AVX2 where the
// CPU has it (about ten times zlib's speed), else plain.
uint32_t Adler32(uint32_t adler, const uint8_t* data, size_t n);

// The PNG file bytes of `image`.
std::string EncodePng(const ImageRgb8& image, const PngOptions& options = PngOptions());
// The same into `png`, reusing its storage: at 6000 x 4000 a fresh 30 MB buffer costs more
// in page faults than the encoding itself, so callers that encode many images keep one.
void EncodePng(const ImageRgb8& image, const PngOptions& options, std::string* png);
// Encodes and writes atomically; throws offsite::Error naming the path on failure.
void WritePng(const std::string& path, const ImageRgb8& image,
              const PngOptions& options = PngOptions());
// The same with the encoded bytes in `scratch` (storage reused between calls).
void WritePng(const std::string& path, const ImageRgb8& image, const PngOptions& options,
              std::string* scratch);

}  // namespace offsite
