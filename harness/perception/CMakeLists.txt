# Two unity batches of five and four files, in this order, which spreads the heavy ones.
horti_library(NAME perception
  SRCS camera_geometry.cc detector.cc map_builder.cc map_stats.cc views.cc
       occupancy_grid.cc occupancy_octree.cc semantic_map.cc tracker.cc
  DEPS core scenes sim
  PRIVATE_DEPS nlohmann_json::nlohmann_json octomap::octomap opencv::opencv
  UNITY_BATCH_SIZE 5)

horti_test(NAME semantic_map_test SRCS test/semantic_map_test.cc DEPS perception)
horti_test(NAME map_builder_test SRCS test/map_builder_test.cc DEPS perception)
horti_test(NAME views_test SRCS test/views_test.cc DEPS perception opencv::opencv)
horti_test(NAME detector_test SRCS test/detector_test.cc DEPS perception)
horti_test(NAME tracker_test SRCS test/tracker_test.cc DEPS perception)
