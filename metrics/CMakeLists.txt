set(embedded_prices ${CMAKE_CURRENT_BINARY_DIR}/default_prices.cc)
add_custom_command(
  OUTPUT ${embedded_prices}
  COMMAND ${CMAKE_COMMAND} -DOUT=${embedded_prices} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/prices.yaml
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_prices.cmake
  DEPENDS prices.yaml embed_prices.cmake)

horti_library(NAME metrics
  SRCS aggregate.cc paired.cc prices.cc spl.cc statistics.cc ${embedded_prices}
  DEPS core store tasks
  UNITY_BATCH_SIZE 0)

horti_test(NAME metrics_test SRCS test/metrics_test.cc DEPS metrics)
horti_test(NAME paired_test SRCS test/paired_test.cc DEPS metrics)

# metrics/paired.h against SciPy: paired_scipy_test.py generates fixtures, runs them through
# paired_fixture_tool and compares. Skipped (exit 77) when the interpreter lacks numpy or SciPy.
if(HORTI_BUILD_TESTS)
  if(EXISTS /usr/bin/python3)
    set(default_python /usr/bin/python3)  # Debian's, where python3-scipy installs
  else()
    set(default_python python3)
  endif()
  set(HORTI_SCIPY_PYTHON ${default_python} CACHE STRING "Python 3 with numpy and SciPy for paired_scipy_test")
  add_executable(paired_fixture_tool test/paired_fixture_tool.cc)
  target_compile_options(paired_fixture_tool PRIVATE ${HORTI_WARNINGS})
  target_link_libraries(paired_fixture_tool PRIVATE horti_metrics nlohmann_json::nlohmann_json)
  add_test(NAME paired_scipy_test
    COMMAND ${HORTI_SCIPY_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test/paired_scipy_test.py
            $<TARGET_FILE:paired_fixture_tool>)
  set_tests_properties(paired_scipy_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# Google Benchmark (libbenchmark-dev): build/metrics/paired_bench times ComparePaired at the size of
# a comparison of two variants (docs/performance.md). Skipped when the package is absent.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(paired_bench bench/paired_bench.cc)
  target_compile_options(paired_bench PRIVATE ${HORTI_WARNINGS})
  target_link_libraries(paired_bench PRIVATE horti_metrics benchmark::benchmark_main)
endif()
