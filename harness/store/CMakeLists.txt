horti_library(NAME store
  SRCS store.cc authors_import.cc internal/schema.cc internal/sqlite.cc
  DEPS core
  PRIVATE_DEPS SQLite::SQLite3 nlohmann_json::nlohmann_json
  UNITY_BATCH_SIZE 0)

horti_test(NAME store_test SRCS test/store_test.cc DEPS store SQLite::SQLite3)
horti_test(NAME authors_import_test SRCS test/authors_import_test.cc DEPS store)
