set(git_commit_cc ${CMAKE_CURRENT_BINARY_DIR}/git_commit.cc)
add_custom_target(horti_git_commit
  COMMAND ${CMAKE_COMMAND} -DOUT=${git_commit_cc} -DSRC_DIR=${PROJECT_SOURCE_DIR}
          -P ${PROJECT_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${git_commit_cc}
  COMMENT "Recording the git commit")

horti_library(NAME episode
  SRCS episode_runner.cc store_sink.cc run.cc model_call_store.cc ${git_commit_cc}
  DEPS core tasks tools tool_schema sim perception control store agent
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
add_dependencies(horti_episode horti_git_commit)
# Where `run` finds the default suites and the shipped maps (HORTI_DATA_DIR overrides it).
target_compile_definitions(horti_episode PRIVATE HORTI_DATA_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")

horti_test(NAME episode_runner_test SRCS test/episode_runner_test.cc DEPS episode)

# The scripted expert (privileged reference operator) and its development runner.
horti_library(NAME expert
  SRCS expert_agent.cc
  DEPS core tasks tools sim perception control episode
  PRIVATE_DEPS mujoco::mujoco nlohmann_json::nlohmann_json)
add_executable(expert_run expert_run.cc)
target_compile_options(expert_run PRIVATE ${HORTI_WARNINGS})
target_link_libraries(expert_run PRIVATE horti_expert horti_scenes)

# The unit tests run by default; each env's suite run is its own ctest test (about a minute each).
horti_test(NAME expert_agent_test SRCS test/expert_agent_test.cc DEPS expert control perception scenes tasks)
if(TARGET expert_agent_test)
  set_tests_properties(expert_agent_test PROPERTIES ENVIRONMENT "GTEST_FILTER=ExpertAgentTest.*;${HORTI_TEST_ENV}")
  # complex_poly runs as the README's main job in CI (.ci/run); a test would repeat it.
  foreach(env mono simple_poly)
    add_test(NAME expert_suite_${env} COMMAND expert_agent_test --gtest_filter=Envs/ExpertSuiteTest.*/${env})
    # The longest tests start first (COST), so that ctest -j packs the short ones around them.
    set_tests_properties(expert_suite_${env} PROPERTIES TIMEOUT 3600 COST 1000 ENVIRONMENT "${HORTI_TEST_ENV}")
  endforeach()
endif()

# The expert behind an OpenAI-compatible mock endpoint (horti-bench mock-vlm --policy expert).
horti_library(NAME expert_policy
  SRCS expert_policy.cc
  DEPS expert episode agent vlm_mock
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
horti_test(NAME expert_policy_test SRCS test/expert_policy_test.cc
  DEPS expert_policy expert episode perception scenes tasks nlohmann_json::nlohmann_json)
