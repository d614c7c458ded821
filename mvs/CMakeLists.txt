find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(TBB REQUIRED)
offsite_add_library(mvs
  PUBLIC offsite_core
  PRIVATE ${OpenCV_LIBS} TBB::tbb)
