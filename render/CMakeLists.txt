# The OSMesa (llvmpipe) offscreen renderer: synthetic images and exact depth at planned
# views, COLMAP poses, and pictures of plans. OSMesa, OpenCV and zlib stay private
# (parallel loops are core's ParallelFor).
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(ZLIB REQUIRED)
offsite_add_library(render
  PUBLIC offsite_core
  PRIVATE PkgConfig::OSMESA ${OpenCV_LIBS} ZLIB::ZLIB)
