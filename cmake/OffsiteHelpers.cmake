# offsite_add_library(<stage> [PUBLIC deps...] [PRIVATE deps...])
# Builds offsite_<stage> from every .cc in the stage folder (one concept per file).
function(offsite_add_library stage)
  cmake_parse_arguments(ARG "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  add_library(offsite_${stage} STATIC ${sources})
  target_include_directories(offsite_${stage} PUBLIC ${OFFSITE_SOURCE_DIR})
  target_link_libraries(offsite_${stage} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  offsite_warnings(offsite_${stage})
endfunction()

function(offsite_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
endfunction()

# offsite_add_tests(<stage> LIBS deps...)
# Every tests/<stage>/<name>_test.cc becomes one executable and one ctest named <stage>/<name>.
function(offsite_add_tests stage)
  cmake_parse_arguments(ARG "" "TIMEOUT" "LIBS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
  foreach(src ${tests})
    get_filename_component(name ${src} NAME_WE)
    string(REGEX REPLACE "_test$" "" short ${name})
    set(target test_${stage}_${short})
    add_executable(${target} ${src})
    target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${target} PRIVATE
      OFFSITE_SOURCE_DIR="${OFFSITE_SOURCE_DIR}"
      OFFSITE_BINARY_DIR="${CMAKE_BINARY_DIR}")
    offsite_warnings(${target})
    add_test(NAME ${stage}/${short} COMMAND ${target})
    # A test that calls GTEST_SKIP exits 0; ctest then reports it as skipped, never passed.
    set_tests_properties(${stage}/${short} PROPERTIES TIMEOUT ${ARG_TIMEOUT}
      SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
      ENVIRONMENT "OFFSITE_SOURCE_DIR=${OFFSITE_SOURCE_DIR};OFFSITE_BINARY_DIR=${CMAKE_BINARY_DIR}")
  endforeach()
endfunction()
