cmake_minimum_required(VERSION 3.22)
project(horti_bench VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(HORTI_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HORTI_BUILD_TESTS "Build the GoogleTest suites" ON)

set(HORTI_TEST_ENV "")
if(HORTI_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  set(HORTI_TEST_ENV "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/cmake/lsan.supp")
endif()

include(cmake/horti.cmake)

# The module table (cmake/modules.table) is a fact, not a wish: configuration fails on an include or
# a DEPS entry it forbids, and every build re-checks when a source or CMakeLists.txt changed (the
# libraries wait for the check). See docs/architecture.md.
include(cmake/module_graph.cmake)
horti_check_module_graph(${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/cmake/modules.table)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS cmake/modules.table)
set(module_graph_stamp ${CMAKE_BINARY_DIR}/module_graph.stamp)
add_custom_command(
  OUTPUT ${module_graph_stamp}
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DSTAMP=${module_graph_stamp}
          -DDEPFILE=${module_graph_stamp}.d -P ${PROJECT_SOURCE_DIR}/cmake/module_graph.cmake
  DEPENDS cmake/modules.table cmake/module_graph.cmake
  DEPFILE ${module_graph_stamp}.d
  COMMENT "Checking the module graph against cmake/modules.table")
add_custom_target(horti_module_graph ALL DEPENDS ${module_graph_stamp})

# Debian's mujoco CMake package lists an include directory of a package it does not depend on
# (libqhull_r), which breaks every target linking it; so find the library and header directly.
find_library(MUJOCO_LIBRARY mujoco REQUIRED)
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
add_library(mujoco::mujoco UNKNOWN IMPORTED)
set_target_properties(mujoco::mujoco PROPERTIES
  IMPORTED_LOCATION ${MUJOCO_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${MUJOCO_INCLUDE_DIR})
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)  # the mock model server's threads (found by GoogleTest otherwise)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
# Cairo draws the comparison charts (`compare --chart`); a build without it has every other part
# and says so when a chart is asked for.
pkg_check_modules(CAIRO IMPORTED_TARGET cairo)
find_package(octomap REQUIRED)
find_package(fcl REQUIRED)
add_library(octomap::octomap INTERFACE IMPORTED)
set_target_properties(octomap::octomap PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "${OCTOMAP_INCLUDE_DIRS}"
  INTERFACE_LINK_LIBRARIES "${OCTOMAP_LIBRARIES}")
# Debian's OMPL config appends the development symlinks of Boost libraries (libboost_serialization.so,
# ...) and ODE to OMPL_LIBRARIES although libompl-dev does not depend on their -dev packages; we use
# none of them directly and libompl.so names its runtime Boost libraries itself, so link only it.
find_package(ompl REQUIRED)
list(GET OMPL_LIBRARIES 0 OMPL_LIBRARY)
add_library(ompl::ompl INTERFACE IMPORTED)
set_target_properties(ompl::ompl PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "${OMPL_INCLUDE_DIRS}"
  INTERFACE_LINK_LIBRARIES "${OMPL_LIBRARY}")
# Only the OpenCV modules we use (core, imgproc, imgcodecs), from their Debian -dev packages; the
# full libopencv-dev would pull in hundreds of megabytes for nothing.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(opencv::opencv INTERFACE IMPORTED)
foreach(module core imgproc imgcodecs)
  find_library(OPENCV_${module}_LIBRARY opencv_${module} REQUIRED)
  list(APPEND opencv_libs ${OPENCV_${module}_LIBRARY})
endforeach()
set_target_properties(opencv::opencv PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "${OPENCV_INCLUDE_DIR}"
  INTERFACE_LINK_LIBRARIES "${opencv_libs}")
find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)

if(HORTI_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  # The check holds the real tree and fires on each kind of forbidden dependency.
  add_test(NAME module_graph_test
    COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DWORK=${CMAKE_BINARY_DIR}/module_graph_test
            -P ${PROJECT_SOURCE_DIR}/cmake/test/module_graph_test.cmake)
endif()

add_subdirectory(core)
add_subdirectory(scenes)
add_subdirectory(tasks)
add_subdirectory(harness/sim)
add_subdirectory(harness/perception)
add_subdirectory(harness/control)
add_subdirectory(harness/tools)
add_subdirectory(harness/store)
add_subdirectory(metrics)
add_subdirectory(reports)
add_subdirectory(agent)
add_subdirectory(agent/expert)
add_subdirectory(harness/episode)
add_subdirectory(agent/expert/test)
add_subdirectory(harness/cli)
