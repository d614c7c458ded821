find_package(PROJ REQUIRED CONFIG)
offsite_add_library(flight
  PUBLIC offsite_core
  PRIVATE PROJ::proj)
