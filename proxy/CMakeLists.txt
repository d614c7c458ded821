# 2.5D footprint proxies: from a ground-truth mesh (top-down height map, layers, outlines at
# three levels of detail) or from a 2D map's footprints (GeoJSON, or any vector format
# GDAL/OGR reads, through PROJ), and the paper's height noise. OpenCV (contours), PROJ,
# GDAL and Clipper stay private.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PROJ REQUIRED CONFIG)
find_package(GDAL REQUIRED)
offsite_add_library(proxy
  PUBLIC offsite_core
  PRIVATE ${OpenCV_LIBS} PROJ::proj GDAL::GDAL polyclipping)
