set(reports_private_deps nlohmann_json::nlohmann_json)
if(CAIRO_FOUND)
  set(chart_source chart.cc)
  list(APPEND reports_private_deps PkgConfig::CAIRO)
else()
  message(STATUS "Cairo not found: `compare --chart` will say that this build draws no charts")
  set(chart_source chart_unavailable.cc)
endif()

horti_library(NAME reports
  SRCS report.cc paper_preset.cc render.cc compare.cc compare_render.cc internal/text.cc
       ${chart_source}
  DEPS core store metrics
  PRIVATE_DEPS ${reports_private_deps}
  UNITY_BATCH_SIZE 0)

horti_test(NAME reports_test SRCS test/reports_test.cc DEPS reports)
horti_test(NAME paper_tables_test SRCS test/paper_tables_test.cc DEPS reports)
horti_test(NAME compare_test SRCS test/compare_test.cc DEPS reports nlohmann_json::nlohmann_json)
