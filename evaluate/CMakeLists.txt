# Evaluation of a reconstruction against a scene's ground truth, and of a view set's
# coverage of it. PCL (point-cloud file reading), nanoflann (nearest-neighbour queries) and
# OpenCV (pictures) stay private to this stage; the planner is linked for the paper's
# reconstructability (planner/reconstructability.h) alone.
find_package(PCL REQUIRED COMPONENTS common io)
find_package(nanoflann REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
offsite_add_library(evaluate
  PUBLIC offsite_core
  PRIVATE offsite_planner pcl_common pcl_io nanoflann::nanoflann ${OpenCV_LIBS})
target_include_directories(offsite_evaluate SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(offsite_evaluate PRIVATE ${PCL_DEFINITIONS})
