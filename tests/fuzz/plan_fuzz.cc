// A plan folder's views.json and path.json (render, export, coverage and picture read
// them): core/plan_io.h ReadViewsJson, ReadPathJson and the flight order from both.
// Input: views.json, a line "#@@", path.json.
#include "core/plan_io.h"
#include "tests/fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace offsite;
  const auto parts = fuzz::SplitInput(data, size, 2);
  const std::string views_path = fuzz::WriteInput(parts[0], "views.json");
  const std::string path_path = fuzz::WriteInput(parts[1], "path.json");
  std::vector<View> views;
  FlightPath flight;
  bool have_views = false, have_path = false;
  fuzz::Refusable("plan views", [&] { views = ReadViewsJson(views_path); have_views = true; });
  fuzz::Refusable("plan path", [&] { flight = ReadPathJson(path_path); have_path = true; });
  if (have_views && have_path)
    fuzz::Refusable("plan order", [&] { ViewsInFlightOrder(views, flight); });
  return 0;
}
