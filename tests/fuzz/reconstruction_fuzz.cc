// Reconstructions handed to `offsite evaluate`: evaluate/reconstruction_io.h
// ReadReconstruction, by extension: offsite's .xyz reader, and the header checks offsite
// makes before PCL reads .ply, .obj and .pcd. The first byte picks the extension.
#include "evaluate/reconstruction_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace offsite;
  if (size == 0) return 0;
  static const char* const kNames[] = {"input.xyz", "input.ply", "input.obj", "input.pcd"};
  const std::string path = fuzz::WriteInput({reinterpret_cast<const char*>(data) + 1, size - 1},
                                            kNames[data[0] % 4]);
  fuzz::Refusable("reconstruction", [&] { ReadReconstruction(path); });
  return 0;
}
