set(git_commit_cc ${CMAKE_CURRENT_BINARY_DIR}/git_commit.cc)
add_custom_target(horti_git_commit
  COMMAND ${CMAKE_COMMAND} -DOUT=${git_commit_cc} -DSRC_DIR=${PROJECT_SOURCE_DIR}
          -P ${PROJECT_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${git_commit_cc}
  COMMENT "Recording the git commit")

horti_library(NAME episode
  SRCS episode_runner.cc supervisor.cc shortest_reference.cc store_sink.cc run.cc sweep.cc
       model_call_store.cc
       ${git_commit_cc}
  DEPS core tasks tools tool_schema sim perception control store agent
  PRIVATE_DEPS nlohmann_json::nlohmann_json
  UNITY_BATCH_SIZE 0)
add_dependencies(horti_episode horti_git_commit)
# Where `run` finds the default suites and the shipped maps (HORTI_DATA_DIR overrides it).
target_compile_definitions(horti_episode PRIVATE HORTI_DATA_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")

horti_test(NAME episode_runner_test SRCS test/episode_runner_test.cc DEPS episode)
horti_test(NAME supervisor_test SRCS test/supervisor_test.cc DEPS episode)
horti_test(NAME shortest_reference_test SRCS test/shortest_reference_test.cc DEPS episode)
horti_test(NAME sweep_test SRCS test/sweep_test.cc DEPS episode)
horti_test(NAME run_test SRCS test/run_test.cc DEPS episode store)

# The expert's development runner.
add_executable(expert_run expert_run.cc)
target_compile_options(expert_run PRIVATE ${HORTI_WARNINGS})
target_link_libraries(expert_run PRIVATE horti_expert_policy horti_expert horti_episode horti_scenes)

# The expert behind an OpenAI-compatible mock endpoint (horti-bench mock-vlm --policy expert).
# Not a unity build: ExpertPolicy::Impl holds a type of expert_policy.cc's anonymous namespace,
# which GCC rejects in a unity unit (-Wsubobject-linkage), and the two files compile in parallel.
horti_library(NAME expert_policy
  SRCS expert_policy.cc expert_flaws.cc expert_factory.cc expert_mock_process.cc
  DEPS expert episode agent vlm_mock
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
horti_test(NAME expert_policy_test SRCS test/expert_policy_test.cc
  DEPS expert_policy expert episode perception scenes tasks nlohmann_json::nlohmann_json)
horti_test(NAME expert_supervisor_test SRCS test/expert_supervisor_test.cc
  DEPS expert_policy expert episode perception scenes tasks)
horti_test(NAME expert_flaws_test SRCS test/expert_flaws_test.cc
  DEPS expert_policy expert episode agent vlm_mock perception scenes tasks nlohmann_json::nlohmann_json)
