horti_library(NAME reports
  SRCS report.cc paper_preset.cc render.cc
  DEPS core store metrics
  UNITY_BATCH_SIZE 0)

horti_test(NAME reports_test SRCS test/reports_test.cc DEPS reports)
horti_test(NAME paper_tables_test SRCS test/paper_tables_test.cc DEPS reports)
