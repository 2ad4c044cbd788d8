horti_library(NAME episode
  SRCS episode_runner.cc
  DEPS core tasks tools tool_schema sim perception control)
