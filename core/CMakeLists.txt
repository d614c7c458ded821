find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
find_package(TBB REQUIRED)
offsite_add_library(core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt spdlog::spdlog Threads::Threads
  PRIVATE embree ${OpenCV_LIBS} polyclipping TBB::tbb)
# GitRevision() (core/git_revision.cc) reads the header the offsite_git_revision target keeps.
target_include_directories(offsite_core PRIVATE ${OFFSITE_GENERATED_DIR})
add_dependencies(offsite_core offsite_git_revision)
