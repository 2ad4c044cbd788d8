add_executable(horti-bench main.cc parse.cc scene_commands.cc map_commands.cc view_commands.cc tools_commands.cc bench_commands.cc nav_commands.cc
  task_commands.cc judge_commands.cc import_commands.cc report_commands.cc mock_commands.cc run_commands.cc
  compare_commands.cc agent_factory.cc sweep_commands.cc)
target_compile_options(horti-bench PRIVATE ${HORTI_WARNINGS})
# Every command file parses CLI11, nlohmann/json and most of our headers: compiled in two unity
# batches (one per core of a 2-core machine) they are parsed twice, not fourteen times.
if(HORTI_UNITY)
  set_target_properties(horti-bench PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 7)
endif()
target_link_libraries(horti-bench PRIVATE horti_expert_policy horti_expert horti_episode horti_agent horti_vlm_mock horti_reports horti_metrics horti_store horti_tools horti_tasks horti_control horti_perception horti_sim horti_scenes horti_core CLI11::CLI11)
target_compile_definitions(horti-bench PRIVATE HORTI_VERSION="${PROJECT_VERSION}")

if(HORTI_BUILD_TESTS)
  add_test(NAME cli_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/cli_test.sh $<TARGET_FILE:horti-bench>)
  set_tests_properties(cli_test PROPERTIES TIMEOUT 300 ENVIRONMENT "${HORTI_TEST_ENV}")
endif()

if(HORTI_BUILD_TESTS)
  add_test(NAME report_cli_test
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/report_cli_test.sh $<TARGET_FILE:horti-bench> ${PROJECT_SOURCE_DIR}/../shared)
  set_tests_properties(report_cli_test PROPERTIES TIMEOUT 300 ENVIRONMENT "${HORTI_TEST_ENV}")
endif()

if(HORTI_BUILD_TESTS)
  add_test(NAME tasks_run_cli_test
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/tasks_run_cli_test.sh $<TARGET_FILE:horti-bench> ${PROJECT_SOURCE_DIR}/../shared)
  set_tests_properties(tasks_run_cli_test PROPERTIES TIMEOUT 1800 COST 900 ENVIRONMENT "${HORTI_TEST_ENV}")
endif()

if(HORTI_BUILD_TESTS)
  add_test(NAME judge_cli_test
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/judge_cli_test.sh $<TARGET_FILE:horti-bench>
            ${PROJECT_SOURCE_DIR}/tasks/calibration/captures.json)
  set_tests_properties(judge_cli_test PROPERTIES TIMEOUT 600 COST 120 ENVIRONMENT "${HORTI_TEST_ENV}")
endif()

if(HORTI_BUILD_TESTS)
  # Runs every ```sh block of README.md, CONTRIBUTING.md and docs/*.md (convention in CONTRIBUTING.md).
  add_test(NAME docs_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/docs_test.sh $<TARGET_FILE:horti-bench>)
  set_tests_properties(docs_test PROPERTIES TIMEOUT 900 COST 300 ENVIRONMENT "${HORTI_TEST_ENV}")
endif()

if(HORTI_BUILD_TESTS)
  add_test(NAME compare_cli_test
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/compare_cli_test.sh $<TARGET_FILE:horti-bench> ${PROJECT_SOURCE_DIR}/../shared)
  set_tests_properties(compare_cli_test PROPERTIES TIMEOUT 900 COST 200 ENVIRONMENT "${HORTI_TEST_ENV}")
endif()

if(HORTI_BUILD_TESTS)
  add_test(NAME sweep_cli_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/sweep_cli_test.sh $<TARGET_FILE:horti-bench>)
  set_tests_properties(sweep_cli_test PROPERTIES TIMEOUT 600 COST 180 ENVIRONMENT "${HORTI_TEST_ENV}")
endif()
