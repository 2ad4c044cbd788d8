add_executable(horti-bench main.cc parse.cc scene_commands.cc map_commands.cc view_commands.cc tools_commands.cc bench_commands.cc nav_commands.cc mock_commands.cc)
target_compile_options(horti-bench PRIVATE ${HORTI_WARNINGS})
target_link_libraries(horti-bench PRIVATE horti_agent horti_vlm_mock horti_tools horti_control horti_perception horti_sim horti_scenes horti_core CLI11::CLI11 mujoco::mujoco)
target_compile_definitions(horti-bench PRIVATE HORTI_VERSION="${PROJECT_VERSION}")

if(HORTI_BUILD_TESTS)
  add_test(NAME cli_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/cli_test.sh $<TARGET_FILE:horti-bench>)
  set_tests_properties(cli_test PROPERTIES TIMEOUT 300 ENVIRONMENT "${HORTI_TEST_ENV}")
endif()
