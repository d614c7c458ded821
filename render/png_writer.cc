#include "render/png_writer.h"

#include <immintrin.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <queue>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/parallel.h"

namespace offsite {

namespace {

constexpr uint32_t kAdlerMod = 65521;

uint32_t Adler32Portable(uint32_t adler, const uint8_t* p, size_t n) {
  uint64_t a = adler & 0xffff, b = adler >> 16;
  while (n > 0) {
    const size_t m = std::min<size_t>(n, 4096);
    for (size_t i = 0; i < m; ++i) {
      a += p[i];
      b += a;
    }
    a %= kAdlerMod;
    b %= kAdlerMod;
    p += m;
    n -= m;
  }
  return static_cast<uint32_t>(b << 16 | a);
}

// The sum of 8 unsigned 32-bit lanes.
__attribute__((target("avx2"))) uint64_t HorizontalSum(__m256i v) {
  alignas(32) uint32_t lanes[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lanes), v);
  uint64_t s = 0;
  for (uint32_t l : lanes) s += l;
  return s;
}

// 32 bytes a step: the byte sums (sad) give a, the bytes weighted 32..1 (maddubs, madd) and
// 32 times the running sum at each step's start give b. Chunks of at most 128 steps keep
// every lane far from overflow before the sums are reduced modulo 65521.
__attribute__((target("avx2"))) uint32_t Adler32Avx2(uint32_t adler, const uint8_t* p,
                                                      size_t n) {
  uint64_t a = adler & 0xffff, b = adler >> 16;
  const __m256i weights = _mm256_setr_epi8(32, 31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20,
                                           19, 18, 17, 16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6,
                                           5, 4, 3, 2, 1);
  const __m256i ones = _mm256_set1_epi16(1);
  const __m256i zero = _mm256_setzero_si256();
  while (n >= 32) {
    const size_t steps = std::min<size_t>(n / 32, 128);
    __m256i sum = zero, prefix = zero, weighted = zero;
    for (size_t k = 0; k < steps; ++k) {
      const __m256i d = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 32 * k));
      prefix = _mm256_add_epi32(prefix, sum);
      sum = _mm256_add_epi32(sum, _mm256_sad_epu8(d, zero));
      weighted = _mm256_add_epi32(weighted, _mm256_madd_epi16(_mm256_maddubs_epi16(d, weights), ones));
    }
    const uint64_t chunk = 32 * steps;
    b += chunk * a + 32 * HorizontalSum(prefix) + HorizontalSum(weighted);
    a += HorizontalSum(sum);
    a %= kAdlerMod;
    b %= kAdlerMod;
    p += chunk;
    n -= chunk;
  }
  return Adler32Portable(static_cast<uint32_t>(b << 16 | a), p, n);
}

}  // namespace

uint32_t Adler32(uint32_t adler, const uint8_t* data, size_t n) {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2 ? Adler32Avx2(adler, data, n) : Adler32Portable(adler, data, n);
}

bool PngOptions::Check() const {
  return compression_level >= 0 && compression_level <= 9 && strip_rows >= 1 &&
         (strategy == "fast" || strategy == "default" || strategy == "filtered" ||
          strategy == "rle" || strategy == "huffman");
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

// --- A Huffman-only DEFLATE coder (RFC 1951), several times faster than zlib's. ---------
// Rendered textures leave LZ77 little to find (zlib's RLE strategy gains about 10 %), so one
// dynamic-Huffman block of literals per strip is nearly as small and costs a histogram and
// a table lookup per byte.

// Huffman code lengths for `freq`, none longer than `max_len`; unused symbols get 0. Where the
// optimal code is too deep, frequencies are flattened and the code rebuilt.
std::vector<int> CodeLengths(std::vector<uint64_t> freq, int max_len) {
  const int n = static_cast<int>(freq.size());
  std::vector<int> len(n, 0);
  for (;;) {
    std::vector<int> used;
    for (int i = 0; i < n; ++i)
      if (freq[i] > 0) used.push_back(i);
    std::fill(len.begin(), len.end(), 0);
    if (used.size() == 1) {
      len[used[0]] = 1;
      return len;
    }
    if (used.empty()) return len;
    // Nodes: leaves then internal; parent links give each leaf's depth.
    std::vector<int> parent(2 * used.size(), -1);
    using Item = std::pair<uint64_t, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
    for (size_t k = 0; k < used.size(); ++k) q.push({freq[used[k]], static_cast<int>(k)});
    int next = static_cast<int>(used.size());
    while (q.size() > 1) {
      const Item a = q.top();
      q.pop();
      const Item b = q.top();
      q.pop();
      parent[a.second] = parent[b.second] = next;
      q.push({a.first + b.first, next++});
    }
    int deepest = 0;
    for (size_t k = 0; k < used.size(); ++k) {
      int d = 0;
      for (int v = static_cast<int>(k); parent[v] >= 0; v = parent[v]) ++d;
      len[used[k]] = d;
      deepest = std::max(deepest, d);
    }
    if (deepest <= max_len) return len;
    for (auto& f : freq)
      if (f > 0) f = (f >> 1) | 1;
  }
}

// Canonical codes (RFC 1951 3.2.2), bit-reversed for least-significant-first writing.
std::vector<uint32_t> CanonicalCodes(const std::vector<int>& len) {
  int max_len = 0;
  for (int l : len) max_len = std::max(max_len, l);
  std::vector<int> count(max_len + 1, 0);
  for (int l : len)
    if (l > 0) ++count[l];
  std::vector<uint32_t> next(max_len + 2, 0);
  uint32_t code = 0;
  for (int bits = 1; bits <= max_len; ++bits) {
    code = (code + count[bits - 1]) << 1;
    next[bits] = code;
  }
  std::vector<uint32_t> out(len.size(), 0);
  for (size_t i = 0; i < len.size(); ++i) {
    if (len[i] == 0) continue;
    uint32_t c = next[len[i]]++, r = 0;
    for (int b = 0; b < len[i]; ++b) r |= ((c >> b) & 1u) << (len[i] - 1 - b);
    out[i] = r;
  }
  return out;
}

// --- The "fast" path: two sweeps over each strip, no intermediate buffers. ------------
// Sweep 1 filters the strip a row at a time (the row stays in L1), counting byte
// frequencies and the Adler-32 of the filtered stream; the Huffman code then gives the
// strip's exact compressed size, so every strip's place in the file is known. Sweep 2
// filters again and writes the codes straight to that place. Nothing is allocated per byte
// and the file is assembled without a copy of the whole.

// "Sub" filter of one image row into `out` (1 + 3 width bytes, filter type first).
void SubFilterRow(const uint8_t* src, size_t row_bytes, uint8_t* out) {
  out[0] = 1;
  for (size_t i = 0; i < 3 && i < row_bytes; ++i) out[1 + i] = src[i];
  for (size_t i = 3; i < row_bytes; ++i) out[1 + i] = static_cast<uint8_t>(src[i] - src[i - 3]);
}

struct FastStrip {
  int y0 = 0, y1 = 0;
  uLong adler = 1;
  size_t raw_bytes = 0;
  std::vector<int> lit_len, cl_len;     // code lengths: literals + end of block; code-length code
  std::vector<uint32_t> lit_code, cl_code;
  int hclen = 19;
  size_t deflated_bytes = 0;  // the block, its end and (but for the last strip) the sync flush
};

constexpr int kMaxLiteralBits = 14;
constexpr int kClOrder[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};

// Sweep 1: frequencies, Adler-32, codes and exact size of strip `st` of `image`.
void PlanStrip(const ImageRgb8& image, bool final, std::vector<uint8_t>* row_buf, FastStrip* st) {
  const size_t row_bytes = static_cast<size_t>(image.width) * 3;
  row_buf->resize(row_bytes + 1);
  uint8_t* f = row_buf->data();
  uint32_t h[4][256] = {};
  uLong adler = 1;
  for (int y = st->y0; y < st->y1; ++y) {
    SubFilterRow(image.At(0, y), row_bytes, f);
    const size_t n = row_bytes + 1;
    size_t i = 0;
    for (; i + 4 <= n; i += 4) {
      ++h[0][f[i]];
      ++h[1][f[i + 1]];
      ++h[2][f[i + 2]];
      ++h[3][f[i + 3]];
    }
    for (; i < n; ++i) ++h[0][f[i]];
    adler = Adler32(static_cast<uint32_t>(adler), f, n);
  }
  st->adler = adler;
  st->raw_bytes = (row_bytes + 1) * static_cast<size_t>(st->y1 - st->y0);
  std::vector<uint64_t> freq(257, 0);
  for (int v = 0; v < 256; ++v)
    freq[v] = static_cast<uint64_t>(h[0][v]) + h[1][v] + h[2][v] + h[3][v];
  freq[256] = 1;  // end of block
  st->lit_len = CodeLengths(freq, kMaxLiteralBits);
  st->lit_code = CanonicalCodes(st->lit_len);
  std::vector<uint64_t> cl_freq(19, 0);
  for (int l : st->lit_len) ++cl_freq[l];
  ++cl_freq[0];  // the one distance code length, 0
  st->cl_len = CodeLengths(cl_freq, 7);
  st->cl_code = CanonicalCodes(st->cl_len);
  st->hclen = 19;
  while (st->hclen > 4 && st->cl_len[kClOrder[st->hclen - 1]] == 0) --st->hclen;
  uint64_t bits = 3 + 5 + 5 + 4 + 3 * static_cast<uint64_t>(st->hclen);
  for (int l : st->lit_len) bits += st->cl_len[l];
  bits += st->cl_len[0];
  for (int v = 0; v <= 256; ++v) bits += freq[v] * st->lit_len[v];
  if (!final) bits += 3;  // the empty stored block's header
  st->deflated_bytes = (bits + 7) / 8 + (final ? 0 : 4);
}

// Least-significant-first bits into memory; `out` needs 8 bytes of slack past the end.
// Literal codes are at most kMaxLiteralBits (14, not DEFLATE's 15) long so that four fit in
// one 64-bit store beside the up to 7 bits left over (a shorter limit costs nothing
// measurable in size: image bytes have codes of 4 to 10 bits).
class FastBitWriter {
 public:
  explicit FastBitWriter(uint8_t* out) : p_(out) {}
  void Put(uint64_t bits, int n) {  // n <= 32
    acc_ |= bits << count_;
    count_ += n;
    Flush();
  }
  // Four codes of at most kMaxLiteralBits each, one store.
  void Put4(uint32_t a, int na, uint32_t b, int nb, uint32_t c, int nc, uint32_t d, int nd) {
    acc_ |= static_cast<uint64_t>(a) << count_;
    count_ += na;
    acc_ |= static_cast<uint64_t>(b) << count_;
    count_ += nb;
    acc_ |= static_cast<uint64_t>(c) << count_;
    count_ += nc;
    acc_ |= static_cast<uint64_t>(d) << count_;
    count_ += nd;
    Flush();
  }
  // Pads to a byte boundary; returns the end of the written bytes.
  uint8_t* Finish() {
    if (count_ > 0) {
      std::memcpy(p_, &acc_, 8);
      p_ += (count_ + 7) / 8;
    }
    acc_ = 0;
    count_ = 0;
    return p_;
  }

 private:
  void Flush() {
    std::memcpy(p_, &acc_, 8);  // little-endian host
    const int bytes = count_ >> 3;
    p_ += bytes;
    acc_ = bytes == 8 ? 0 : acc_ >> (8 * bytes);
    count_ &= 7;
  }
  uint8_t* p_;
  uint64_t acc_ = 0;
  int count_ = 0;
};

// Sweep 2: the strip's deflate bytes (exactly st.deflated_bytes) into `out`, which has 8
// bytes of slack.
void WriteStrip(const ImageRgb8& image, const FastStrip& st, bool final,
                std::vector<uint8_t>* row_buf, uint8_t* out) {
  const size_t row_bytes = static_cast<size_t>(image.width) * 3;
  row_buf->resize(row_bytes + 1);
  uint8_t* f = row_buf->data();
  FastBitWriter w(out);
  w.Put(final ? 1 : 0, 1);
  w.Put(2, 2);  // dynamic Huffman
  w.Put(0, 5);  // HLIT: 257 literal/length codes
  w.Put(0, 5);  // HDIST: 1 distance code
  w.Put(static_cast<uint64_t>(st.hclen - 4), 4);
  for (int i = 0; i < st.hclen; ++i) w.Put(static_cast<uint64_t>(st.cl_len[kClOrder[i]]), 3);
  for (int l : st.lit_len) w.Put(st.cl_code[l], st.cl_len[l]);
  w.Put(st.cl_code[0], st.cl_len[0]);  // the distance code length
  uint32_t code[256];
  int nbits[256];
  for (int v = 0; v < 256; ++v) {
    code[v] = st.lit_code[v];
    nbits[v] = st.lit_len[v];
  }
  for (int y = st.y0; y < st.y1; ++y) {
    SubFilterRow(image.At(0, y), row_bytes, f);
    const size_t n = row_bytes + 1;
    size_t i = 0;
    for (; i + 4 <= n; i += 4)
      w.Put4(code[f[i]], nbits[f[i]], code[f[i + 1]], nbits[f[i + 1]], code[f[i + 2]],
             nbits[f[i + 2]], code[f[i + 3]], nbits[f[i + 3]]);
    for (; i < n; ++i) w.Put(code[f[i]], nbits[f[i]]);
  }
  w.Put(st.lit_code[256], st.lit_len[256]);
  if (!final) w.Put(0, 3);  // empty stored block
  uint8_t* end = w.Finish();
  if (!final) {
    std::memcpy(end, "\x00\x00\xff\xff", 4);
    end += 4;
  }
  OFFSITE_CHECK(static_cast<size_t>(end - out) == st.deflated_bytes,
                "PNG strip size {} differs from its plan {}", end - out, st.deflated_bytes);
}

void PutU32At(uint8_t* p, uint32_t v) {
  p[0] = static_cast<uint8_t>(v >> 24);
  p[1] = static_cast<uint8_t>(v >> 16);
  p[2] = static_cast<uint8_t>(v >> 8);
  p[3] = static_cast<uint8_t>(v);
}

// The whole PNG with the fast coder: one IDAT chunk per strip, each written in place.
void EncodePngFast(const ImageRgb8& image, int strip_rows, std::string* out) {
  const int num_strips = (image.height + strip_rows - 1) / strip_rows;
  std::vector<FastStrip> strips(num_strips);
  ParallelFor(static_cast<size_t>(num_strips), 0, 1, [&](size_t begin, size_t end) {
    std::vector<uint8_t> row_buf;
    for (int s = static_cast<int>(begin); s < static_cast<int>(end); ++s) {
      strips[s].y0 = s * strip_rows;
      strips[s].y1 = std::min(image.height, strips[s].y0 + strip_rows);
      PlanStrip(image, s + 1 == num_strips, &row_buf, &strips[s]);
    }
  });
  std::string ihdr;
  PutU32(&ihdr, static_cast<uint32_t>(image.width));
  PutU32(&ihdr, static_cast<uint32_t>(image.height));
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bit, RGB, deflate, filters, no interlace
  std::string head("\x89PNG\r\n\x1a\n", 8);
  PutChunk(&head, "IHDR", ihdr);
  // Chunk s: length, "IDAT", the zlib header (first), the strip's bytes, the Adler-32
  // (last), CRC.
  std::vector<size_t> offset(num_strips + 1);
  offset[0] = head.size();
  for (int s = 0; s < num_strips; ++s) {
    const size_t data = strips[s].deflated_bytes + (s == 0 ? 2 : 0) + (s + 1 == num_strips ? 4 : 0);
    offset[s + 1] = offset[s] + 12 + data;
  }
  const size_t iend = 12;
  // Reusing the caller's storage: a fresh 30 MB buffer costs more in page faults than the
  // whole encoding.
  std::string& png = *out;
  png.resize(offset[num_strips] + iend + 8);  // 8 bytes of slack for the bit writer
  std::memcpy(&png[0], head.data(), head.size());
  uLong adler = 1;
  for (const FastStrip& st : strips)
    adler = adler32_combine(adler, st.adler, static_cast<z_off_t>(st.raw_bytes));
  uint8_t* base = reinterpret_cast<uint8_t*>(&png[0]);
  // Each strip writes its chunk but for the length: the bit writer's slack (up to 7 bytes
  // past the data) may fall on its own CRC and the next chunk's length, never further, so
  // the lengths are written after all strips.
  ParallelFor(static_cast<size_t>(num_strips), 0, 1, [&](size_t begin, size_t end) {
    std::vector<uint8_t> row_buf;
    for (int s = static_cast<int>(begin); s < static_cast<int>(end); ++s) {
      uint8_t* c = base + offset[s];
      const size_t data_bytes = offset[s + 1] - offset[s] - 12;
      std::memcpy(c + 4, "IDAT", 4);
      uint8_t* d = c + 8;
      if (s == 0) {
        d[0] = 0x78;  // deflate, 32K window
        d[1] = 0x01;  // fastest
        d += 2;
      }
      WriteStrip(image, strips[s], s + 1 == num_strips, &row_buf, d);
      if (s + 1 == num_strips) PutU32At(d + strips[s].deflated_bytes, static_cast<uint32_t>(adler));
      const uLong crc = crc32(0L, c + 4, static_cast<uInt>(data_bytes + 4));
      PutU32At(c + 8 + data_bytes, static_cast<uint32_t>(crc));
    }
  });
  for (int s = 0; s < num_strips; ++s)
    PutU32At(base + offset[s], static_cast<uint32_t>(offset[s + 1] - offset[s] - 12));
  uint8_t* e = base + offset[num_strips];
  PutU32At(e, 0);
  std::memcpy(e + 4, "IEND", 4);
  PutU32At(e + 8, static_cast<uint32_t>(crc32(0L, e + 4, 4)));
  png.resize(offset[num_strips] + iend);
}

// One strip of the zlib coder: its filtered rows deflated (a sync flush ends it, Z_FINISH
// the last), their Adler-32 and their size.
struct ZlibStrip {
  std::string deflated;
  uLong adler = 1;
  size_t raw_bytes = 0;
};

ZlibStrip DeflateStrip(const ImageRgb8& image, int s, int num_strips, const PngOptions& options) {
  const int y0 = s * options.strip_rows;
  const int y1 = std::min(image.height, y0 + options.strip_rows);
  std::vector<uint8_t> raw;
  FilterRows(image, y0, y1, &raw);
  ZlibStrip st;
  st.raw_bytes = raw.size();
  st.adler = adler32(1L, raw.data(), static_cast<uInt>(raw.size()));
  const bool last = s + 1 == num_strips;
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
  const int rc = deflate(&z, last ? Z_FINISH : Z_SYNC_FLUSH);
  const bool ok = last ? rc == Z_STREAM_END : (rc == Z_OK && z.avail_in == 0);
  st.deflated.resize(st.deflated.size() - z.avail_out);
  deflateEnd(&z);
  OFFSITE_CHECK(ok, "deflate failed ({})", rc);
  return st;
}

// Strip s's IDAT chunk: the zlib header before the first, the Adler-32 of all after the last.
std::string IdatChunk(const ZlibStrip& strip, int s, int num_strips, uLong adler) {
  std::string data;
  if (s == 0) data += std::string("\x78\x01", 2);  // deflate, 32K window, fastest
  data += strip.deflated;
  if (s + 1 == num_strips) PutU32(&data, static_cast<uint32_t>(adler));
  std::string chunk;
  chunk.reserve(data.size() + 12);
  PutChunk(&chunk, "IDAT", data);
  return chunk;
}

}  // namespace

std::string EncodePng(const ImageRgb8& image, const PngOptions& options) {
  std::string png;
  EncodePng(image, options, &png);
  return png;
}

void EncodePng(const ImageRgb8& image, const PngOptions& options, std::string* out) {
  OFFSITE_REQUIRE(options.Check(), "invalid PNG options (level 0..9, strategy, strip_rows >= 1)");
  OFFSITE_REQUIRE(image.width > 0 && image.height > 0, "cannot encode an empty image as PNG");
  if (options.strategy == "fast") {
    EncodePngFast(image, options.strip_rows, out);
    return;
  }
  const int num_strips = (image.height + options.strip_rows - 1) / options.strip_rows;
  std::vector<ZlibStrip> strips(num_strips);
  ParallelFor(static_cast<size_t>(num_strips), 0, 1, [&](size_t begin, size_t end) {
    for (int s = static_cast<int>(begin); s < static_cast<int>(end); ++s)
      strips[s] = DeflateStrip(image, s, num_strips, options);
  });

  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  PutU32(&ihdr, static_cast<uint32_t>(image.width));
  PutU32(&ihdr, static_cast<uint32_t>(image.height));
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8 bit, RGB, deflate, filters, no interlace
  PutChunk(&png, "IHDR", ihdr);
  uLong adler = 1;
  for (const ZlibStrip& st : strips)
    adler = adler32_combine(adler, st.adler, static_cast<z_off_t>(st.raw_bytes));
  std::vector<std::string> idat(num_strips);
  ParallelFor(static_cast<size_t>(num_strips), 0, 1, [&](size_t begin, size_t end) {
    for (int s = static_cast<int>(begin); s < static_cast<int>(end); ++s)
      idat[s] = IdatChunk(strips[s], s, num_strips, adler);
  });
  size_t total = png.size() + 12;
  for (const auto& c : idat) total += c.size();
  png.reserve(total);
  for (const auto& c : idat) png += c;
  PutChunk(&png, "IEND", std::string());
  *out = std::move(png);
}

void WritePng(const std::string& path, const ImageRgb8& image, const PngOptions& options) {
  std::string scratch;
  WritePng(path, image, options, &scratch);
}

void WritePng(const std::string& path, const ImageRgb8& image, const PngOptions& options,
              std::string* scratch) {
  EncodePng(image, options, scratch);
  const std::string& bytes = *scratch;
  WriteFileAtomically(
      path, [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); },
      true);
}

}  // namespace offsite
