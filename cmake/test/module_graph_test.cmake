# Proves that the module-graph check (cmake/module_graph.cmake) holds the real tree and fires on
# each kind of forbidden dependency. Run by ctest:
#   cmake -DSRC=<repository root> -DWORK=<scratch folder> -P module_graph_test.cmake
cmake_minimum_required(VERSION 3.22)

set(checker "${SRC}/cmake/module_graph.cmake")
set(table "${SRC}/cmake/modules.table")
set(failures 0)

# Runs the checker on `root`; sets rc and err in the caller.
function(run_check root)
  execute_process(COMMAND ${CMAKE_COMMAND} -DROOT=${root} -DTABLE=${table} -P ${checker}
                  RESULT_VARIABLE code ERROR_VARIABLE text OUTPUT_QUIET)
  set(rc ${code} PARENT_SCOPE)
  set(err "${text}" PARENT_SCOPE)
endfunction()

function(expect_pass what root)
  run_check(${root})
  if(NOT rc EQUAL 0)
    message(SEND_ERROR "FAIL ${what}: the check failed:\n${err}")
    math(EXPR n "${failures} + 1")
    set(failures ${n} PARENT_SCOPE)
  else()
    message(STATUS "ok   ${what}")
  endif()
endfunction()

# A minimal tree that passes: two modules, a sealed library inside its module and an internal header.
function(write_minimal_tree root)
  file(REMOVE_RECURSE "${root}")
  file(WRITE "${root}/core/error.h" "#pragma once\n#include <string>\n")
  file(WRITE "${root}/harness/sim/world.h" "#pragma once\n#include \"core/error.h\"\n")
  file(WRITE "${root}/harness/sim/world.cc" "#include \"harness/sim/world.h\"\n\n#include <mujoco/mujoco.h>\n")
  file(WRITE "${root}/harness/sim/internal/raw.h" "#pragma once\n#include <mujoco/mujoco.h>\n")
  file(WRITE "${root}/harness/control/arm.cc" "#include \"harness/sim/world.h\"\n")
  file(WRITE "${root}/harness/control/CMakeLists.txt"
       "horti_library(NAME control\n  SRCS arm.cc\n  DEPS core sim\n  PRIVATE_DEPS fcl)\n")
  file(WRITE "${root}/harness/sim/CMakeLists.txt"
       "horti_library(NAME sim SRCS world.cc DEPS core scenes PRIVATE_DEPS mujoco::mujoco)\n")
  file(WRITE "${root}/agent/CMakeLists.txt" "horti_library(NAME agent SRCS a.cc DEPS core)\n")
  file(WRITE "${root}/agent/a.cc" "#include \"core/error.h\"\n")
endfunction()

# The minimal tree with one file (path, content) added or replaced: the check must fail and say
# `expected`.
function(expect_fail what path content expected)
  set(root "${WORK}/case")
  write_minimal_tree("${root}")
  if(NOT path STREQUAL "")
    file(WRITE "${root}/${path}" "${content}")
  endif()
  run_check(${root})
  string(FIND "${err}" "${expected}" at)
  if(rc EQUAL 0 OR at LESS 0)
    message(SEND_ERROR "FAIL ${what}: expected a failure saying\n  ${expected}\ngot rc=${rc}:\n${err}")
    math(EXPR n "${failures} + 1")
    set(failures ${n} PARENT_SCOPE)
  else()
    message(STATUS "ok   ${what}")
  endif()
endfunction()

expect_pass("the repository passes" "${SRC}")

write_minimal_tree("${WORK}/case")
expect_pass("the minimal tree passes" "${WORK}/case")

expect_fail("a module includes one it may not use" "core/bad.cc"
            "// text\n#include \"core/error.h\"\n#include \"harness/sim/world.h\"\n"
            "core/bad.cc:3: `#include \"harness/sim/world.h\"`: module sim is not one core may use")
expect_fail("another module's internal header" "harness/control/peek.cc"
            "#include \"harness/sim/internal/raw.h\"\n"
            "harness/control/peek.cc:1: `#include \"harness/sim/internal/raw.h\"`: an internal header of module sim")
expect_fail("a sealed library outside its module" "harness/control/jac.cc"
            "#include \"harness/sim/world.h\"\n\n#include <mujoco/mujoco.h>\n"
            "harness/control/jac.cc:3: `#include <mujoco/mujoco.h>`: sealed library mujoco, which module control may not use")
expect_fail("a sealed library in a public header" "harness/sim/renderer.h"
            "#pragma once\n#include <GL/osmesa.h>\n"
            "harness/sim/renderer.h:2: `#include <GL/osmesa.h>`: sealed library GL in a public header")
expect_fail("a DEPS entry naming a module it may not use" "agent/CMakeLists.txt"
            "# the agents\nhorti_library(NAME agent\n  SRCS a.cc\n  DEPS core control)\n"
            "agent/CMakeLists.txt:2: agent DEPS control: target control of module control, which agent may not use")
expect_fail("a DEPS entry naming a sealed library" "agent/CMakeLists.txt"
            "horti_library(NAME agent SRCS a.cc DEPS core PRIVATE_DEPS mujoco::mujoco)\n"
            "agent/CMakeLists.txt:1: agent DEPS mujoco::mujoco: sealed library mujoco, which module agent may not use")

file(REMOVE_RECURSE "${WORK}/case")
if(failures GREATER 0)
  message(FATAL_ERROR "${failures} module graph case(s) failed")
endif()
