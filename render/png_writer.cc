#include "render/png_writer.h"

#include <tbb/parallel_for.h>
#include <zlib.h>

#include <cstring>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"

namespace offsite {

bool PngOptions::Check() const {
  return compression_level >= 0 && compression_level <= 9 && strip_rows >= 1 &&
         (strategy == "default" || strategy == "filtered" || strategy == "rle" ||
          strategy == "huffman");
}

namespace {

int ZlibStrategy(const std::string& s) {
  if (s == "filtered") return Z_FILTERED;
  if (s == "rle") return Z_RLE;
  if (s == "huffman") return Z_HUFFMAN_ONLY;
  return Z_DEFAULT_STRATEGY;
}

void PutU32(std::string* out, uint32_t v) {
  const char b[4] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                     static_cast<char>(v >> 8), static_cast<char>(v)};
  out->append(b, 4);
}

// Appends a chunk: length, type, data, CRC of type and data.
void PutChunk(std::string* out, const char type[4], const std::string& data) {
  PutU32(out, static_cast<uint32_t>(data.size()));
  out->append(type, 4);
  out->append(data);
  uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(type), 4);
  crc = crc32(crc, reinterpret_cast<const Bytef*>(data.data()), static_cast<uInt>(data.size()));
  PutU32(out, static_cast<uint32_t>(crc));
}

// Rows [y0, y1) with the PNG "Sub" filter (each byte minus the byte one pixel to the left).
void FilterRows(const ImageRgb8& im, int y0, int y1, std::vector<uint8_t>* out) {
  const size_t row_bytes = static_cast<size_t>(im.width) * 3;
  out->resize((row_bytes + 1) * (y1 - y0));
  uint8_t* dst = out->data();
  for (int y = y0; y < y1; ++y) {
    const uint8_t* src = im.At(0, y);
    *dst++ = 1;  // filter type Sub
    for (size_t i = 0; i < 3 && i < row_bytes; ++i) dst[i] = src[i];
    for (size_t i = 3; i < row_bytes; ++i) dst[i] = static_cast<uint8_t>(src[i] - src[i - 3]);
    dst += row_bytes;
  }
}

}  // namespace

std::string EncodePng(const ImageRgb8& image, const PngOptions& options) {
  OFFSITE_REQUIRE(options.Check(), "invalid PNG options (level 0..9, strategy, strip_rows >= 1)");
  OFFSITE_REQUIRE(image.width > 0 && image.height > 0, "cannot encode an empty image as PNG");
  const int num_strips = (image.height + options.strip_rows - 1) / options.strip_rows;
  struct Strip {
    std::string deflated;
    uLong adler = 1;
    size_t raw_bytes = 0;
  };
  std::vector<Strip> strips(num_strips);
  tbb::parallel_for(0, num_strips, [&](int s) {
    const int y0 = s * options.strip_rows;
    const int y1 = std::min(image.height, y0 + options.strip_rows);
    std::vector<uint8_t> raw;
    FilterRows(image, y0, y1, &raw);
    Strip& st = strips[s];
    st.raw_bytes = raw.size();
    st.adler = adler32(1L, raw.data(), static_cast<uInt>(raw.size()));
    z_stream z;
    std::memset(&z, 0, sizeof(z));
    OFFSITE_CHECK(deflateInit2(&z, options.compression_level, Z_DEFLATED, -15, 8,
                               ZlibStrategy(options.strategy)) == Z_OK,
                  "deflateInit2 failed");
    st.deflated.resize(deflateBound(&z, static_cast<uLong>(raw.size())) + 16);
    z.next_in = raw.data();
    z.avail_in = static_cast<uInt>(raw.size());
    z.next_out = reinterpret_cast<Bytef*>(st.deflated.data());
    z.avail_out = static_cast<uInt>(st.deflated.size());
    const bool last = s + 1 == num_strips;
    const int rc = deflate(&z, last ? Z_FINISH : Z_SYNC_FLUSH);
    const bool ok = last ? rc == Z_STREAM_END : (rc == Z_OK && z.avail_in == 0);
    st.deflated.resize(st.deflated.size() - z.avail_out);
    deflateEnd(&z);
    OFFSITE_CHECK(ok, "deflate failed ({})", rc);
  });

  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  PutU32(&ihdr, static_cast<uint32_t>(image.width));
  PutU32(&ihdr, static_cast<uint32_t>(image.height));
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bit, RGB, deflate, filters, no interlace
  PutChunk(&png, "IHDR", ihdr);
  uLong adler = 1;
  for (const Strip& st : strips)
    adler = adler32_combine(adler, st.adler, static_cast<z_off_t>(st.raw_bytes));
  // One IDAT per strip: the zlib header before the first, the Adler-32 after the last.
  std::vector<std::string> idat(num_strips);
  tbb::parallel_for(0, num_strips, [&](int s) {
    std::string data;
    if (s == 0) data += std::string("\x78\x01", 2);  // deflate, 32K window, fastest
    data += strips[s].deflated;
    if (s + 1 == num_strips) PutU32(&data, static_cast<uint32_t>(adler));
    std::string chunk;
    chunk.reserve(data.size() + 12);
    PutChunk(&chunk, "IDAT", data);
    idat[s] = std::move(chunk);
  });
  size_t total = png.size() + 12;
  for (const auto& c : idat) total += c.size();
  png.reserve(total);
  for (const auto& c : idat) png += c;
  PutChunk(&png, "IEND", std::string());
  return png;
}

void WritePng(const std::string& path, const ImageRgb8& image, const PngOptions& options) {
  const std::string bytes = EncodePng(image, options);
  WriteFileAtomically(
      path, [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); },
      true);
}

}  // namespace offsite
