# Building heights from satellite shadows (shadow detection, direction, the sun's position,
# georeferenced images) or from a DSM raster (GDAL), and the synthetic satellite image of a
# ground-truth scene (CPU ray casting through core). Heights are attached to a 2D map's
# footprints, hence offsite_proxy.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PROJ REQUIRED CONFIG)
find_package(TIFF REQUIRED)
find_package(GDAL REQUIRED)
find_library(GEOTIFF_LIBRARY NAMES geotiff REQUIRED)
offsite_add_library(heights
  PUBLIC offsite_proxy offsite_core
  PRIVATE ${OpenCV_LIBS} PROJ::proj TIFF::TIFF ${GEOTIFF_LIBRARY} GDAL::GDAL)
