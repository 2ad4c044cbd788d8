add_library(horti_stb_impl STATIC internal/stb_impl.c)
target_include_directories(horti_stb_impl PRIVATE ${STB_INCLUDE_DIR}/..)

horti_library(NAME sim
  SRCS world.cc renderer.cc image_io.cc internal/mujoco_guard.cc
  DEPS core scenes
  PRIVATE_DEPS mujoco::mujoco PkgConfig::OSMESA horti_stb_impl
  UNITY_BATCH_SIZE 0)
target_include_directories(horti_sim PRIVATE ${STB_INCLUDE_DIR}/..)
# Renderer::Impl holds types of renderer.cc's anonymous namespace; merged into a unity unit, GCC
# takes the file for a header and rejects that (-Wsubobject-linkage).
set_source_files_properties(renderer.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

horti_test(NAME world_test SRCS test/world_test.cc DEPS sim mujoco::mujoco)
horti_test(NAME renderer_test SRCS test/renderer_test.cc DEPS sim)
