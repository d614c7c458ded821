// scene.json files: core/scene_config.h ReadSceneConfig (every key, camera, no-fly zone,
// ROI, the stages' default blocks kept as JSON).
#include "core/scene_config.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path =
      offsite::fuzz::WriteInput({reinterpret_cast<const char*>(data), size}, "scene.json");
  offsite::fuzz::Refusable("scene_json", [&] { offsite::ReadSceneConfig(path); });
  return 0;
}
