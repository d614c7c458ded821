// 2D maps of building footprints: proxy/geojson_footprints.h ReadFootprintsGeoJson (CRS,
// rings, holes, repair, heights), then the proxy lifted from them.
#include "proxy/geojson_footprints.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace offsite;
  const std::string path = fuzz::WriteInput({reinterpret_cast<const char*>(data), size},
                                            "footprints.geojson");
  GeoJsonOptions options;
  options.default_height_m = 10;  // lift every footprint, so the proxy builder sees them all
  fuzz::Refusable("geojson", [&] { ProxyFromGeoJson(path, options); });
  return 0;
}
