horti_library(NAME tools
  SRCS argument_validation.cc tool_registry.cc tool_schema.cc
  DEPS core sim perception control
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

horti_test(NAME tool_schema_test SRCS test/tool_schema_test.cc DEPS tools nlohmann_json::nlohmann_json)
horti_test(NAME tool_registry_test SRCS test/tool_registry_test.cc DEPS tools nlohmann_json::nlohmann_json)
