horti_library(NAME perception
  SRCS camera_geometry.cc occupancy_grid.cc semantic_map.cc views.cc
  DEPS core scenes sim
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv::opencv)

horti_test(NAME views_test SRCS test/views_test.cc DEPS perception opencv::opencv)
