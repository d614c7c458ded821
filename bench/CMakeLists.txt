# Benchmarks print figures; they are never part of ctest. Every bench/<name>_bench.cc
# becomes build/bench/bench_<name>, linked against every stage library.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "_bench$" "" short ${name})
  add_executable(bench_${short} ${src})
  target_link_libraries(bench_${short} PRIVATE ${OFFSITE_STAGE_LIBS})
  target_compile_definitions(bench_${short} PRIVATE OFFSITE_SOURCE_DIR="${OFFSITE_SOURCE_DIR}")
  offsite_warnings(bench_${short})
endforeach()
