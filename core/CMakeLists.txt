horti_library(NAME core
  SRCS authors_worlds.cc error.cc file_io.cc rng.cc sha256.cc text_format.cc vocabulary.cc
       yaml_reader.cc
  DEPS Eigen3::Eigen
  PRIVATE_DEPS OpenSSL::Crypto yaml-cpp
  UNITY_BATCH_SIZE 4)

horti_test(NAME core_test SRCS test/rng_test.cc test/error_test.cc test/authors_worlds_test.cc DEPS core)
horti_test(NAME sha256_test SRCS test/sha256_test.cc DEPS core)
horti_test(NAME yaml_reader_test SRCS test/yaml_reader_test.cc DEPS core)
horti_test(NAME vocabulary_test SRCS test/vocabulary_test.cc DEPS core)
