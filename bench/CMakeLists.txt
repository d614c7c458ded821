# Benchmarks print figures (and write them as JSON with --json FILE, for scripts/bench-report);
# ctest only runs each once on tiny inputs (tests/bench/), never asserting a timing. Every
# bench/<name>_bench.cc becomes build/bench/bench_<name>, linked against every stage library
# and bench_json.cc (the command line and the JSON document the benches share).
find_package(CLI11 REQUIRED)
add_library(offsite_bench_json STATIC ${CMAKE_CURRENT_SOURCE_DIR}/bench_json.cc)
target_link_libraries(offsite_bench_json PUBLIC offsite_core CLI11::CLI11)
offsite_warnings(offsite_bench_json)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "_bench$" "" short ${name})
  add_executable(bench_${short} ${src})
  target_link_libraries(bench_${short} PRIVATE ${OFFSITE_STAGE_LIBS} offsite_bench_json)
  target_compile_definitions(bench_${short} PRIVATE OFFSITE_SOURCE_DIR="${OFFSITE_SOURCE_DIR}")
  offsite_warnings(bench_${short})
endforeach()
