horti_library(NAME episode
  SRCS episode_runner.cc
  DEPS core tasks tools tool_schema sim perception control)

horti_test(NAME episode_runner_test SRCS test/episode_runner_test.cc DEPS episode)
