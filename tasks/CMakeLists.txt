horti_library(NAME tasks
  SRCS task.cc plant_selection.cc judge.cc prompt_parser.cc
  DEPS core scenes
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
