horti_library(NAME episode
  SRCS episode_runner.cc store_sink.cc
  DEPS core tasks tools tool_schema sim perception control store
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

horti_test(NAME episode_runner_test SRCS test/episode_runner_test.cc DEPS episode)
