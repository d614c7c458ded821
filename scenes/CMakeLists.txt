find_package(assimp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PROJ REQUIRED CONFIG)
# GeoTIFF georeferencing of satellite images (heights from shadows).
find_package(TIFF REQUIRED)
find_library(GEOTIFF_LIBRARY NAMES geotiff REQUIRED)
offsite_add_library(scenes
  PUBLIC offsite_core
  PRIVATE assimp::assimp ${OpenCV_LIBS} PROJ::proj polyclipping TIFF::TIFF ${GEOTIFF_LIBRARY})
# Benchmark scenes are found by name under the source tree.
target_compile_definitions(offsite_scenes PRIVATE OFFSITE_SCENES_DIR="${OFFSITE_SOURCE_DIR}/scenes")
