find_package(OpenCV REQUIRED COMPONENTS core imgcodecs imgproc)
offsite_add_library(core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt spdlog::spdlog Threads::Threads
  PRIVATE embree ${OpenCV_LIBS} polyclipping)
target_compile_definitions(offsite_core PRIVATE OFFSITE_GIT_REVISION="${OFFSITE_GIT_REVISION}")
