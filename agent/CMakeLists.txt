# The agents (VLM, random, human) and the VLM's mock server. libcurl and cpp-httplib stay
# private to the libraries that adapt them. The imported targets are made global because static
# libraries carry their private link dependencies to whoever links them (the CLI, elsewhere).
find_package(CURL REQUIRED)

pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
set_target_properties(CURL::libcurl PROPERTIES IMPORTED_GLOBAL TRUE)

set(HORTI_PROMPT_PACKS zero_shot.yaml few_shot.yaml)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_prompts.cc)
list(TRANSFORM HORTI_PROMPT_PACKS PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/prompts/ OUTPUT_VARIABLE pack_paths)
list(JOIN HORTI_PROMPT_PACKS "," pack_list)
add_custom_command(
  OUTPUT ${embedded}
  COMMAND ${CMAKE_COMMAND} -DOUT=${embedded} -DPACKS=${pack_list}
          -DSRC_DIR=${CMAKE_CURRENT_SOURCE_DIR}/prompts -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_prompts.cmake
  DEPENDS ${pack_paths} embed_prompts.cmake
  COMMENT "Embedding built-in prompt packs")

horti_library(NAME agent
  SRCS human_agent.cc random_agent.cc
       vlm/concurrency_limiter.cc vlm/model_call_cache.cc vlm/model_client.cc vlm/prompt_pack.cc
       vlm/vlm_agent.cc vlm/internal/base64.cc ${embedded}
  DEPS core tool_schema
  PRIVATE_DEPS nlohmann_json::nlohmann_json CURL::libcurl
  UNITY_BATCH_SIZE 0)

horti_library(NAME vlm_mock
  SRCS vlm/mock_server.cc
  DEPS core
  PRIVATE_DEPS nlohmann_json::nlohmann_json PkgConfig::HTTPLIB Threads::Threads)

horti_test(NAME model_client_test SRCS vlm/test/model_client_test.cc DEPS agent vlm_mock nlohmann_json::nlohmann_json)
horti_test(NAME vlm_agent_test SRCS vlm/test/vlm_agent_test.cc DEPS agent vlm_mock nlohmann_json::nlohmann_json)
horti_test(NAME prompt_pack_test SRCS vlm/test/prompt_pack_test.cc DEPS agent)
horti_test(NAME concurrency_limiter_test SRCS vlm/test/concurrency_limiter_test.cc DEPS agent)
horti_test(NAME mock_server_test SRCS vlm/test/mock_server_test.cc DEPS agent vlm_mock nlohmann_json::nlohmann_json PkgConfig::HTTPLIB)
horti_test(NAME random_agent_test SRCS test/random_agent_test.cc DEPS agent)
horti_test(NAME human_agent_test SRCS test/human_agent_test.cc DEPS agent)
