# The offsite planner: samples, candidate views, reconstructability, MaxiMin, safe-zone tour,
# and the baseline planners. Embree is reached through core's RayCaster.
offsite_add_library(planner
  PUBLIC offsite_core)
