#include "render/png_writer.h"

#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <queue>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"

namespace offsite {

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

class BitWriter {
 public:
  explicit BitWriter(std::string* out) : out_(out) {}
  // Appends the low `n` bits of `bits` (n <= 32), least significant first.
  void Put(uint64_t bits, int n) {
    acc_ |= bits << count_;
    count_ += n;
    if (count_ >= 32) {
      const uint32_t w = static_cast<uint32_t>(acc_);
      out_->append(reinterpret_cast<const char*>(&w), 4);  // little-endian host
      acc_ >>= 32;
      count_ -= 32;
    }
  }
  void AlignToByte() {
    while (count_ > 0) {
      out_->push_back(static_cast<char>(acc_ & 0xff));
      acc_ >>= 8;
      count_ = std::max(0, count_ - 8);
    }
    acc_ = 0;
  }

 private:
  std::string* out_;
  uint64_t acc_ = 0;
  int count_ = 0;
};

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

// `data` as one dynamic-Huffman block of literals; with `final` the stream's last block,
// otherwise followed by an empty stored block so that the output ends on a byte boundary
// and the next strip's blocks can follow it (as zlib's Z_SYNC_FLUSH does).
std::string HuffmanDeflate(const uint8_t* data, size_t size, bool final) {
  std::vector<uint64_t> freq(257, 0);
  {
    uint64_t h[4][256] = {};
    size_t i = 0;
    for (; i + 4 <= size; i += 4) {
      ++h[0][data[i]];
      ++h[1][data[i + 1]];
      ++h[2][data[i + 2]];
      ++h[3][data[i + 3]];
    }
    for (; i < size; ++i) ++h[0][data[i]];
    for (int v = 0; v < 256; ++v) freq[v] = h[0][v] + h[1][v] + h[2][v] + h[3][v];
  }
  freq[256] = 1;  // end of block
  const std::vector<int> lit_len = CodeLengths(freq, 15);
  const std::vector<uint32_t> lit_code = CanonicalCodes(lit_len);
  // Code lengths 0..15 written plainly with the code-length code (no repeat symbols);
  // then one distance code length of 0 (no distances: RFC 1951 3.2.7).
  std::vector<int> lengths(lit_len.begin(), lit_len.end());
  lengths.push_back(0);
  std::vector<uint64_t> cl_freq(19, 0);
  for (int l : lengths) ++cl_freq[l];
  const std::vector<int> cl_len = CodeLengths(cl_freq, 7);
  const std::vector<uint32_t> cl_code = CanonicalCodes(cl_len);
  static const int kOrder[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};
  int hclen = 19;
  while (hclen > 4 && cl_len[kOrder[hclen - 1]] == 0) --hclen;

  std::string out;
  out.reserve(size * 9 / 10 + 1024);
  BitWriter w(&out);
  w.Put(final ? 1 : 0, 1);
  w.Put(2, 2);        // dynamic Huffman
  w.Put(0, 5);        // HLIT: 257 literal/length codes
  w.Put(0, 5);        // HDIST: 1 distance code
  w.Put(hclen - 4, 4);
  for (int i = 0; i < hclen; ++i) w.Put(cl_len[kOrder[i]], 3);
  for (int l : lengths) w.Put(cl_code[l], cl_len[l]);
  uint32_t code[256];
  int nbits[256];
  for (int v = 0; v < 256; ++v) {
    code[v] = lit_code[v];
    nbits[v] = lit_len[v];
  }
  for (size_t i = 0; i < size; ++i) w.Put(code[data[i]], nbits[data[i]]);
  w.Put(lit_code[256], lit_len[256]);
  if (!final) {
    w.Put(0, 3);  // empty stored block
    w.AlignToByte();
    out.append("\x00\x00\xff\xff", 4);
  } else {
    w.AlignToByte();
  }
  return out;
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
    const bool last = s + 1 == num_strips;
    if (options.strategy == "fast") {
      st.deflated = HuffmanDeflate(raw.data(), raw.size(), last);
      return;
    }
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
