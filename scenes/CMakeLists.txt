# Scenes: scene.json lookup, mesh files through assimp, the procedural benchmark scenes.
find_package(assimp REQUIRED)
# PROJ: the horizontal part of a CityJSON file's compound reference system.
find_package(PROJ REQUIRED CONFIG)
offsite_add_library(scenes
  PUBLIC offsite_core
  PRIVATE assimp::assimp PROJ::proj)
# Benchmark scenes are found by name under the source tree.
target_compile_definitions(offsite_scenes PRIVATE OFFSITE_SCENES_DIR="${OFFSITE_SOURCE_DIR}/scenes")
