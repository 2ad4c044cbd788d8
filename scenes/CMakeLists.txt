set(HORTI_SCENE_FILES complex_poly.yaml mono.yaml simple_poly.yaml)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_scenes.cc)
list(TRANSFORM HORTI_SCENE_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/ OUTPUT_VARIABLE scene_paths)
list(JOIN HORTI_SCENE_FILES "," scene_list)
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUT=${embedded} -DSCENES=${scene_list}
          -DSRC_DIR=${CMAKE_CURRENT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_scenes.cmake
  DEPENDS ${scene_paths} embed_scenes.cmake
  COMMENT "Embedding built-in scenes")

horti_library(NAME scenes
  SRCS builtin_scenes.cc geometry.cc plant_generator.cc robot_model.cc scene.cc scene_spec.cc ${embedded}
  DEPS core
  PRIVATE_DEPS nlohmann_json::nlohmann_json
  UNITY_BATCH_SIZE 4)

horti_test(NAME scene_spec_test SRCS test/scene_spec_test.cc DEPS scenes)
horti_test(NAME scene_build_test SRCS test/scene_build_test.cc DEPS scenes nlohmann_json::nlohmann_json)
horti_test(NAME authors_worlds_test SRCS test/authors_worlds_test.cc DEPS scenes PkgConfig::TINYXML2)
