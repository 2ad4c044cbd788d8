# The expert's tests run whole episodes through the runner (harness/episode), so this directory is
# added after it. The unit tests run by default; each env's suite run is its own ctest test.
horti_test(NAME expert_agent_test SRCS expert_agent_test.cc
  DEPS expert_policy expert episode control perception scenes tasks)
if(TARGET expert_agent_test)
  set_tests_properties(expert_agent_test PROPERTIES ENVIRONMENT "GTEST_FILTER=ExpertAgentTest.*;${HORTI_TEST_ENV}")
  # complex_poly runs as the README's main job in CI (.ci/run); a test would repeat it.
  foreach(env mono simple_poly)
    add_test(NAME expert_suite_${env} COMMAND expert_agent_test --gtest_filter=Envs/ExpertSuiteTest.*/${env})
    # The longest tests start first (COST), so that ctest -j packs the short ones around them.
    set_tests_properties(expert_suite_${env} PROPERTIES TIMEOUT 3600 COST 1000 ENVIRONMENT "${HORTI_TEST_ENV}")
  endforeach()
endif()
