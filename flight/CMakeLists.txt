find_package(PROJ REQUIRED CONFIG)
find_package(ZLIB REQUIRED)
offsite_add_library(flight
  PUBLIC offsite_core
  PRIVATE PROJ::proj ZLIB::ZLIB)
