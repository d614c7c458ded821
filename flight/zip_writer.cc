#include "flight/zip_writer.h"

#include <zlib.h>

#include "core/error.h"

namespace offsite {

uint32_t Crc32(const void* data, size_t size, uint32_t crc) {
  return static_cast<uint32_t>(crc32_z(crc, static_cast<const Bytef*>(data), size));
}

static void Put16(std::string* s, uint32_t v) {
  s->push_back(static_cast<char>(v & 0xFF));
  s->push_back(static_cast<char>((v >> 8) & 0xFF));
}
static void Put32(std::string* s, uint32_t v) {
  Put16(s, v & 0xFFFF);
  Put16(s, v >> 16);
}

std::string BuildStoredZip(const std::vector<ZipEntry>& entries) {
  OFFSITE_REQUIRE(entries.size() < 0xFFFF, "zip: {} entries need ZIP64", entries.size());
  constexpr uint32_t kDosTime = 0;                    // 00:00:00
  constexpr uint32_t kDosDate = (0 << 9) | (1 << 5) | 1;  // 1980-01-01
  std::string out, central;
  for (const auto& e : entries) {
    OFFSITE_REQUIRE(!e.name.empty() && e.name[0] != '/' && e.name.find("..") == std::string::npos &&
                        e.name.find('\\') == std::string::npos,
                    "zip: bad entry name \"{}\"", e.name);
    OFFSITE_REQUIRE(e.data.size() < 0xFFFFFFFFull && out.size() + e.data.size() < 0xFFFFFFFFull,
                    "zip: entry {} needs ZIP64", e.name);
    const uint32_t crc = Crc32(e.data.data(), e.data.size());
    const uint32_t size = static_cast<uint32_t>(e.data.size());
    const uint32_t offset = static_cast<uint32_t>(out.size());
    // Local file header.
    Put32(&out, 0x04034b50);
    Put16(&out, 10);  // version needed: 1.0 (stored)
    Put16(&out, 0);   // flags
    Put16(&out, 0);   // method: store
    Put16(&out, kDosTime);
    Put16(&out, kDosDate);
    Put32(&out, crc);
    Put32(&out, size);  // compressed
    Put32(&out, size);  // uncompressed
    Put16(&out, static_cast<uint32_t>(e.name.size()));
    Put16(&out, 0);  // extra length
    out += e.name;
    out += e.data;
    // Central directory record.
    Put32(&central, 0x02014b50);
    Put16(&central, 20);  // made by: MS-DOS, spec 2.0
    Put16(&central, 10);  // version needed
    Put16(&central, 0);
    Put16(&central, 0);
    Put16(&central, kDosTime);
    Put16(&central, kDosDate);
    Put32(&central, crc);
    Put32(&central, size);
    Put32(&central, size);
    Put16(&central, static_cast<uint32_t>(e.name.size()));
    Put16(&central, 0);  // extra
    Put16(&central, 0);  // comment
    Put16(&central, 0);  // disk number
    Put16(&central, 0);  // internal attributes
    Put32(&central, 0);  // external attributes
    Put32(&central, offset);
    central += e.name;
  }
  const uint32_t central_offset = static_cast<uint32_t>(out.size());
  out += central;
  // End of central directory.
  Put32(&out, 0x06054b50);
  Put16(&out, 0);
  Put16(&out, 0);
  Put16(&out, static_cast<uint32_t>(entries.size()));
  Put16(&out, static_cast<uint32_t>(entries.size()));
  Put32(&out, static_cast<uint32_t>(central.size()));
  Put32(&out, central_offset);
  Put16(&out, 0);  // comment length
  return out;
}

}  // namespace offsite
