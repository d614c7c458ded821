# The OSMesa (llvmpipe) offscreen renderer: synthetic images and exact depth at planned
# views, COLMAP poses, and pictures of plans. OSMesa, OpenCV, zlib and TBB stay private.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(ZLIB REQUIRED)
find_package(TBB REQUIRED)
offsite_add_library(render
  PUBLIC offsite_core
  PRIVATE PkgConfig::OSMESA ${OpenCV_LIBS} ZLIB::ZLIB TBB::tbb)
