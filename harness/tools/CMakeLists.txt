# The schemas and argument checks stand alone so that agents can depend on them without the handlers
# (and so without the simulator).
horti_library(NAME tool_schema
  SRCS argument_validation.cc tool_schema.cc
  DEPS core
  PRIVATE_DEPS nlohmann_json::nlohmann_json
  UNITY_BATCH_SIZE 0)

horti_library(NAME tools
  SRCS tool_registry.cc
  DEPS core tool_schema sim perception control
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

horti_test(NAME tool_schema_test SRCS test/tool_schema_test.cc DEPS tool_schema nlohmann_json::nlohmann_json)
horti_test(NAME tool_registry_test SRCS test/tool_registry_test.cc DEPS tools nlohmann_json::nlohmann_json)
