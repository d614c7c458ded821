// COLMAP text models (a render folder's sparse/ read by mvs; external models read by the
// evaluator's tools): core/colmap_io.h ReadColmapTextModel and ReadColmapPoints3D.
// Input: cameras.txt, a line "#@@", images.txt, a line "#@@", points3D.txt.
#include "core/colmap_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace offsite;
  const auto parts = fuzz::SplitInput(data, size, 3);
  const std::string cameras = fuzz::WriteInput(parts[0], "cameras.txt");
  fuzz::WriteInput(parts[1], "images.txt");
  const std::string points = fuzz::WriteInput(parts[2], "points3D.txt");
  const std::string dir = cameras.substr(0, cameras.rfind('/'));
  fuzz::Refusable("colmap model", [&] { ReadColmapTextModel(dir); });
  fuzz::Refusable("colmap points3D", [&] { ReadColmapPoints3D(points); });
  return 0;
}
