# Helpers that every module uses, so that warnings, include roots and test registration stay uniform.
#
#   horti_library(NAME sim SRCS world.cc renderer.cc DEPS core scenes PRIVATE_DEPS mujoco::mujoco)
#   horti_test(NAME world_test SRCS test/world_test.cc DEPS sim)
#   horti_library(NAME tasks SRCS ... DEPS core scenes UNITY_BATCH_SIZE 0)
#
# Library targets are named horti_<NAME>; DEPS name other horti modules (without the prefix) or imported
# targets. PUBLIC deps are only our own modules: third-party headers stay inside the module that adapts
# them, so third-party targets belong in PRIVATE_DEPS.

# -Wno-restrict: GCC 12 reports false -Wrestrict errors inside std::string concatenation at -O2
# (GCC bug 105329). -Wno-missing-field-initializers: aggregate initialisation with defaults is intended.
set(HORTI_WARNINGS -Wall -Wextra -Werror -Wno-missing-field-initializers -Wno-restrict)

# GNU gold (part of binutils) links horti-bench in about 0.2 s where the default BFD ld takes 1.5 s,
# and each test program likewise; the last link of a build waits for everything else, so that time
# is never overlapped. Used where the toolchain has it.
include(CheckLinkerFlag)
check_linker_flag(CXX -fuse-ld=gold HORTI_HAVE_GOLD)
if(HORTI_HAVE_GOLD)
  add_link_options(-fuse-ld=gold)
endif()

# Precompiled headers (opt-in). Nearly every translation unit parses the standard library, Eigen (our
# math vocabulary, in public headers) and nlohmann/json; -DHORTI_PCH=ON precompiles them once for
# every library (and once, with GoogleTest, for every test). Measured on a loaded 2-core machine
# (CPU seconds, two alternating runs): tool_registry.cc 13.6/11.9 without, 11.1/9.6 with; a light
# unit such as rng.cc 0.7/0.4 without, 1.5/1.7 with (it loads a 150 MB header image it does not
# need), plus about 30 s to build the two headers. That is a few percent on a full build, not
# proven, so it is off by default. On top of the unity batches (below) it saved 3% of the CPU time
# of the batches (257 s against 263 s, in alternation), less than building the header costs, and
# GCC 12 then reports false -Wstringop-overflow and -Warray-bounds errors in several files. Not
# with ccache unless ccache is configured for it (sloppiness=pch_defines,time_macros): it would
# cache none of these compiles.
option(HORTI_PCH "Precompile the standard library, Eigen and nlohmann/json headers" OFF)
set(HORTI_PCH_HEADERS
  <algorithm> <array> <cmath> <cstdint> <functional> <map> <memory> <optional> <set> <sstream>
  <string> <string_view> <unordered_map> <utility> <vector>
  <Eigen/Core> <Eigen/Geometry> <nlohmann/json.hpp>)

# The shared precompiled header of `kind` (lib or test), made on first use (the packages it needs are
# found after this file is included). Every target that reuses it links the header-only libraries
# it holds, so that a compile for which GCC rejects the precompiled copy still finds the headers.
function(_horti_use_pch target kind)
  if(NOT HORTI_PCH)
    return()
  endif()
  set(pch horti_pch_${kind})
  if(NOT TARGET ${pch})
    set(anchor ${CMAKE_BINARY_DIR}/${pch}.cc)
    if(NOT EXISTS ${anchor})
      file(WRITE ${anchor} "// Anchor of the shared precompiled header (cmake/horti.cmake).\n")
    endif()
    add_library(${pch} STATIC ${anchor})
    target_compile_options(${pch} PRIVATE ${HORTI_WARNINGS})
    target_link_libraries(${pch} PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
    set(headers ${HORTI_PCH_HEADERS})
    if(kind STREQUAL "test")
      target_link_libraries(${pch} PUBLIC GTest::gtest)
      list(APPEND headers <gtest/gtest.h>)
      target_compile_definitions(${pch} PRIVATE
        HORTI_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        HORTI_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
    endif()
    target_precompile_headers(${pch} PRIVATE ${headers})
  endif()
  target_link_libraries(${target} PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
  if(kind STREQUAL "test")
    target_link_libraries(${target} PRIVATE GTest::gtest)
  endif()
  target_precompile_headers(${target} REUSE_FROM ${pch})
endfunction()

# Unity builds. A library that gives UNITY_BATCH_SIZE n compiles its sources merged, n to a
# translation unit (0: all in one), so the headers they share (the standard library, Eigen,
# nlohmann/json) are parsed, and their templates instantiated and optimised, once per batch instead
# of once per file. A source that cannot share a unit (see SKIP_UNITY_BUILD_INCLUSION next to it)
# compiles alone. A library on the build's critical path takes two batches, so that both cores of a
# 2-core machine work on it; the others take one. Files of one library must therefore not define
# the same name in an anonymous namespace. -DHORTI_UNITY=OFF compiles every file alone (to check
# that each includes what it uses).
option(HORTI_UNITY "Compile the libraries that ask for it (and horti-bench) as unity batches" ON)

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
  cmake_parse_arguments(ARG "" "NAME;UNITY_BATCH_SIZE" "SRCS;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(horti_${ARG_NAME} STATIC ${ARG_SRCS})
  if(HORTI_UNITY AND DEFINED ARG_UNITY_BATCH_SIZE)
    set_target_properties(horti_${ARG_NAME} PROPERTIES
      UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${ARG_UNITY_BATCH_SIZE})
    # Generated sources (embedded data, the git commit) compile alone: a data edit or a new commit
    # then recompiles one small file, not a batch.
    foreach(src IN LISTS ARG_SRCS)
      get_source_file_property(generated ${src} GENERATED)
      if(generated)
        set_source_files_properties(${src} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
      endif()
    endforeach()
  endif()
  target_include_directories(horti_${ARG_NAME} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(horti_${ARG_NAME} PRIVATE ${HORTI_WARNINGS})
  _horti_resolve_deps(pub ${ARG_DEPS})
  _horti_resolve_deps(priv ${ARG_PRIVATE_DEPS})
  target_link_libraries(horti_${ARG_NAME} PUBLIC ${pub} PRIVATE ${priv})
  if(TARGET horti_module_graph)
    add_dependencies(horti_${ARG_NAME} horti_module_graph)
  endif()
  _horti_use_pch(horti_${ARG_NAME} lib)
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
  _horti_use_pch(${ARG_NAME} test)
  add_test(NAME ${ARG_NAME} COMMAND ${ARG_NAME})
  set_tests_properties(${ARG_NAME} PROPERTIES TIMEOUT 600 ENVIRONMENT "${HORTI_TEST_ENV}")
endfunction()
