# Fuzz targets, one per parser a user feeds with a file (docs/testing.md). Every build
# makes fuzz_replay_<name> and the test fuzz/<name>, which replays the seed corpus and the
# inputs of past findings in corpus/<name>/; a build with OFFSITE_FUZZ (clang; scripts/fuzz)
# also makes the libFuzzer binary fuzz_<name>.
add_library(offsite_fuzz_input STATIC fuzz_input.cc)
target_link_libraries(offsite_fuzz_input PUBLIC offsite_core)

function(offsite_fuzz_target name)
  add_executable(fuzz_replay_${name} ${name}_fuzz.cc replay_main.cc)
  target_link_libraries(fuzz_replay_${name} PRIVATE offsite_fuzz_input ${ARGN})
  offsite_warnings(fuzz_replay_${name})
  add_test(NAME fuzz/${name} COMMAND fuzz_replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz/${name} PROPERTIES TIMEOUT 300)
  if(OFFSITE_FUZZ)
    add_executable(fuzz_${name} ${name}_fuzz.cc)
    target_link_libraries(fuzz_${name} PRIVATE offsite_fuzz_input ${ARGN})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(offsite_fuzzers fuzz_${name})
  endif()
endfunction()

if(OFFSITE_FUZZ)
  add_custom_target(offsite_fuzzers)
endif()
offsite_fuzz_target(ply offsite_core)
offsite_fuzz_target(scene_json offsite_core)
offsite_fuzz_target(options offsite_planner offsite_mvs offsite_render offsite_flight
                    offsite_evaluate offsite_heights offsite_proxy)
offsite_fuzz_target(geojson offsite_proxy)
offsite_fuzz_target(plan offsite_core)
offsite_fuzz_target(colmap offsite_core)
offsite_fuzz_target(reconstruction offsite_evaluate)
offsite_fuzz_target(pfm offsite_core)
