// A minimal ZIP archive writer (method 0, STORE) for KMZ files: CRC-32, local headers, a
// central directory. Entries get a fixed 1980-01-01 time stamp so the bytes are deterministic.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace offsite {

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320) as ZIP uses it: zlib's crc32.
uint32_t Crc32(const void* data, size_t size, uint32_t crc = 0);

struct ZipEntry {
  std::string name;  // forward slashes, relative, ASCII
  std::string data;
};

// The archive's bytes. Throws on names that are empty, absolute, contain "..", or when
// the archive would need ZIP64 (entry or archive over 4 GiB, more than 65535 entries).
std::string BuildStoredZip(const std::vector<ZipEntry>& entries);

}  // namespace offsite
