set(embedded_prices ${CMAKE_CURRENT_BINARY_DIR}/default_prices.cc)
add_custom_command(
  OUTPUT ${embedded_prices}
  COMMAND ${CMAKE_COMMAND} -DOUT=${embedded_prices} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/prices.yaml
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_prices.cmake
  DEPENDS prices.yaml embed_prices.cmake)

horti_library(NAME metrics
  SRCS aggregate.cc prices.cc spl.cc statistics.cc ${embedded_prices}
  DEPS core store tasks
  UNITY_BATCH_SIZE 0)

horti_test(NAME metrics_test SRCS test/metrics_test.cc DEPS metrics)
