horti_library(NAME core
  SRCS error.cc file_io.cc rng.cc text_format.cc
  DEPS Eigen3::Eigen)

horti_test(NAME core_test SRCS test/rng_test.cc test/error_test.cc DEPS core)
