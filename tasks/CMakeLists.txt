horti_library(NAME tasks
  SRCS task.cc plant_selection.cc judge_rules.cc judge.cc prompt_parser.cc generator.cc suite.cc seed_import.cc
       spl_references.cc
  DEPS core scenes
  PRIVATE_DEPS nlohmann_json::nlohmann_json
  UNITY_BATCH_SIZE 0)

horti_test(NAME judge_test SRCS test/judge_test.cc DEPS tasks)
horti_test(NAME prompt_parser_test SRCS test/prompt_parser_test.cc DEPS tasks nlohmann_json::nlohmann_json)
horti_test(NAME generator_test SRCS test/generator_test.cc DEPS tasks)
horti_test(NAME judge_rules_test SRCS test/judge_rules_test.cc DEPS tasks)
horti_test(NAME task_test SRCS test/task_test.cc DEPS tasks nlohmann_json::nlohmann_json)
horti_test(NAME suite_test SRCS test/suite_test.cc DEPS tasks nlohmann_json::nlohmann_json)
horti_test(NAME seed_import_test SRCS test/seed_import_test.cc DEPS tasks)
