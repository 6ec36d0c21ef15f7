cmake_minimum_required(VERSION 3.22)
project(interplay VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(INTERPLAY_BUILD_TESTS "Build the GoogleTest suites" ON)
option(INTERPLAY_BUILD_BENCH "Build the Google Benchmark binaries" ON)
option(INTERPLAY_WERROR "Treat warnings as errors" OFF)
option(INTERPLAY_BUILD_PYTHON "Build the Python module (when pybind11 and /usr/bin/python3 are found)" ON)

# The static libraries go into the shared libinterplay and the Python module.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# Debian ships GeographicLib's find module outside CMake's default module path.
list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(pugixml REQUIRED)
find_package(GeographicLib REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

add_library(interplay_warnings INTERFACE)
target_compile_options(interplay_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                    -Wno-sign-conversion)
if(INTERPLAY_WERROR)
  target_compile_options(interplay_warnings INTERFACE -Werror)
endif()

add_subdirectory(kernels)
add_subdirectory(engine)
add_subdirectory(tools)
if(INTERPLAY_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(INTERPLAY_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
# After tests/: the module's pytest suite uses a program defined there.
if(INTERPLAY_BUILD_PYTHON)
  add_subdirectory(python)
endif()
