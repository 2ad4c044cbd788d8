# Helpers that every module uses, so that warnings, include roots and test registration stay uniform.
#
#   horti_library(NAME sim SRCS world.cc renderer.cc DEPS core scenes PRIVATE_DEPS mujoco::mujoco)
#   horti_test(NAME world_test SRCS test/world_test.cc DEPS sim)
#
# Library targets are named horti_<NAME>; DEPS name other horti modules (without the prefix) or imported
# targets. PUBLIC deps are only our own modules: third-party headers stay inside the module that adapts
# them, so third-party targets belong in PRIVATE_DEPS.

# -Wno-restrict: GCC 12 reports false -Wrestrict errors inside std::string concatenation at -O2
# (GCC bug 105329). -Wno-missing-field-initializers: aggregate initialisation with defaults is intended.
set(HORTI_WARNINGS -Wall -Wextra -Werror -Wno-missing-field-initializers -Wno-restrict)

function(_horti_resolve_deps out)
  set(resolved)
  foreach(dep IN LISTS ARGN)
    if(TARGET horti_${dep})
      list(APPEND resolved horti_${dep})
    else()
      list(APPEND resolved ${dep})
    endif()
  endforeach()
  set(${out} ${resolved} PARENT_SCOPE)
endfunction()

function(horti_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(horti_${ARG_NAME} STATIC ${ARG_SRCS})
  target_include_directories(horti_${ARG_NAME} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(horti_${ARG_NAME} PRIVATE ${HORTI_WARNINGS})
  _horti_resolve_deps(pub ${ARG_DEPS})
  _horti_resolve_deps(priv ${ARG_PRIVATE_DEPS})
  target_link_libraries(horti_${ARG_NAME} PUBLIC ${pub} PRIVATE ${priv})
  if(TARGET horti_module_graph)
    add_dependencies(horti_${ARG_NAME} horti_module_graph)
  endif()
endfunction()

function(horti_test)
  if(NOT HORTI_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "NAME" "SRCS;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SRCS})
  target_compile_options(${ARG_NAME} PRIVATE ${HORTI_WARNINGS})
  _horti_resolve_deps(deps ${ARG_DEPS})
  target_link_libraries(${ARG_NAME} PRIVATE ${deps} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${ARG_NAME} PRIVATE
    HORTI_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HORTI_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  add_test(NAME ${ARG_NAME} COMMAND ${ARG_NAME})
  set_tests_properties(${ARG_NAME} PROPERTIES TIMEOUT 600 ENVIRONMENT "${HORTI_TEST_ENV}")
endfunction()
