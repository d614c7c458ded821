// Depth and normal maps read back by mvs and fuse: core/image.h ReadPfm (PFM) and
// ReadColmapArray (COLMAP's dense arrays). The first byte picks the reader.
#include "core/image.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace offsite;
  if (size == 0) return 0;
  const bool pfm = data[0] % 2 == 0;
  const std::string path = fuzz::WriteInput({reinterpret_cast<const char*>(data) + 1, size - 1},
                                            pfm ? "map.pfm" : "map.bin");
  fuzz::Refusable("pfm", [&] { pfm ? (void)ReadPfm(path) : (void)ReadColmapArray(path); });
  return 0;
}
