cmake_minimum_required(VERSION 3.18)
# C is enabled because PCL's VTK dependency needs it.
project(offsite VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ccache, when installed, shares objects between build trees (and rebuilds).
find_program(OFFSITE_CCACHE ccache)
if(OFFSITE_CCACHE)
  set(CMAKE_C_COMPILER_LAUNCHER ${OFFSITE_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${OFFSITE_CCACHE})
endif()

# Sanitizers for every target (scripts/test --sanitize builds build-sanitize with
# "address,undefined"): GCC's -fsanitize list, UBSan findings fatal.
set(OFFSITE_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
if(OFFSITE_SANITIZE)
  add_compile_options(-fsanitize=${OFFSITE_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${OFFSITE_SANITIZE})
endif()

# libFuzzer binaries of tests/fuzz (scripts/fuzz builds build-fuzz with clang, this and
# OFFSITE_SANITIZE=address,undefined): every target compiled with fuzzer coverage.
option(OFFSITE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
if(OFFSITE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "OFFSITE_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(OffsiteHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
find_package(embree 3 REQUIRED)
find_package(GTest REQUIRED)

# The git revision is recorded next to every run's outputs: a header rewritten by every
# build when HEAD has moved (cmake/git_revision.cmake), so it is never the configured one.
set(OFFSITE_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
set(OFFSITE_REVISION_HEADER ${OFFSITE_GENERATED_DIR}/offsite_git_revision.h)
set(OFFSITE_REVISION_COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}
    -DOUT=${OFFSITE_REVISION_HEADER} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/git_revision.cmake)
execute_process(COMMAND ${OFFSITE_REVISION_COMMAND})
add_custom_target(offsite_git_revision COMMAND ${OFFSITE_REVISION_COMMAND}
                  BYPRODUCTS ${OFFSITE_REVISION_HEADER}
                  COMMENT "git revision" VERBATIM)

enable_testing()

set(OFFSITE_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
# The stage libraries, core first; every arrow between them points one way (CONVENTIONS.md).
set(OFFSITE_STAGES core scenes proxy heights planner render mvs evaluate flight)
set(OFFSITE_STAGE_LIBS)
foreach(stage ${OFFSITE_STAGES})
  add_subdirectory(${stage})
  list(APPEND OFFSITE_STAGE_LIBS offsite_${stage})
endforeach()
add_subdirectory(app)
add_subdirectory(tests)
add_subdirectory(bench)
