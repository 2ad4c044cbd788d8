horti_library(NAME perception
  SRCS camera_geometry.cc occupancy_grid.cc semantic_map.cc
  DEPS core scenes sim
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
