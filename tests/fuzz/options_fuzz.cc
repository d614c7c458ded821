// Options files (--options FILE) and the scene.json blocks they share: the JSON file read by
// core/json_io.h ReadJsonFile, then every stage's options struct read from it.
#include "core/json_io.h"
#include "evaluate/coverage.h"
#include "evaluate/evaluate_options.h"
#include "flight/export_mission.h"
#include "heights/shadow_pipeline.h"
#include "mvs/mvs_options.h"
#include "planner/planner_options.h"
#include "proxy/geojson_footprints.h"
#include "render/renderer.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace offsite;
  const std::string path = fuzz::WriteInput({reinterpret_cast<const char*>(data), size},
                                            "options.json");
  Json j;
  bool parsed = false;
  fuzz::Refusable("options", [&] { j = ReadJsonFile(path); parsed = true; });
  if (!parsed) return 0;
  const std::string ctx = path;
  fuzz::Refusable("options planner", [&] { PlannerOptions::FromJson(j, ctx); });
  fuzz::Refusable("options mvs", [&] { MvsOptions::FromJson(j, ctx, MvsOptions{}); });
  fuzz::Refusable("options render", [&] { RenderOptions::FromJson(j, ctx); });
  fuzz::Refusable("options export", [&] { ExportOptions::FromJson(j, ctx); });
  fuzz::Refusable("options evaluate", [&] { EvaluateOptionsFromJson(j, ctx); });
  fuzz::Refusable("options coverage", [&] { CoverageOptions::FromJson(j, ctx, CoverageOptions{}); });
  fuzz::Refusable("options heights", [&] { HeightsOptions::FromJson(j, ctx, HeightsOptions{}); });
  fuzz::Refusable("options footprints", [&] { GeoJsonOptions::FromJson(j, ctx, GeoJsonOptions{}); });
  return 0;
}
