// PLY meshes and clouds read by offsite's own reader (scene meshes, proxies, fused clouds):
// core/ply_io.h ReadPly.
#include "core/ply_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path =
      offsite::fuzz::WriteInput({reinterpret_cast<const char*>(data), size}, "input.ply");
  offsite::fuzz::Refusable("ply", [&] { offsite::ReadPly(path); });
  return 0;
}
