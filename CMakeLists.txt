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
option(INTERPLAY_FUZZ "Build the libFuzzer targets in fuzz/ (Clang; see tools/fuzz.sh)" OFF)
option(INTERPLAY_BUILD_PYTHON "Build the Python module (when pybind11 and /usr/bin/python3 are found)" ON)

# The static libraries go into the shared libinterplay and the Python module.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Hidden by default: libinterplay.so exports only what INTERPLAY_API marks (interplay/export.h).
set(CMAKE_C_VISIBILITY_PRESET hidden)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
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
# MPI (Debian's OpenMPI): `mpirun -np R interplay eval|fit|scale` as R cooperating ranks
# (docs/cluster.md). Only engine/cluster/ calls it; the program still runs alone without mpirun.
find_package(MPI COMPONENTS CXX QUIET)
option(INTERPLAY_MPI "Run eval, fit and scale as MPI ranks under mpirun/srun (default: on when MPI is found)" ${MPI_CXX_FOUND})
if(INTERPLAY_MPI AND NOT MPI_CXX_FOUND)
  find_package(MPI COMPONENTS CXX REQUIRED)
endif()

add_library(interplay_warnings INTERFACE)
target_compile_options(interplay_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                    -Wno-sign-conversion)
if(INTERPLAY_WERROR)
  target_compile_options(interplay_warnings INTERFACE -Werror)
endif()

# One static library per module (the kernels and each folder of engine/), named interplay_NAME, with
# its headers in NAME/include. It links the modules it USES (the ones directly below it) PUBLIC and
# so sees their headers, and no other module's: an include that runs the wrong way does not compile.
# The uses are recorded for the include-direction check (tests/CMakeLists.txt).
function(interplay_module name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;USES;PUBLIC;PRIVATE")
  add_library(interplay_${name} ${arg_SOURCES})
  add_library(interplay::${name} ALIAS interplay_${name})
  target_include_directories(interplay_${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  list(TRANSFORM arg_USES PREPEND interplay_ OUTPUT_VARIABLE used_targets)
  target_link_libraries(interplay_${name} PUBLIC ${used_targets} ${arg_PUBLIC} PRIVATE ${arg_PRIVATE} interplay_warnings)
  set_property(GLOBAL APPEND PROPERTY INTERPLAY_MODULES ${name})
  set_property(GLOBAL PROPERTY INTERPLAY_MODULE_${name}_USES "${arg_USES}")
  file(RELATIVE_PATH folder ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  set_property(GLOBAL PROPERTY INTERPLAY_MODULE_${name}_FOLDER "${folder}")
endfunction()

add_subdirectory(kernels)
add_subdirectory(engine)
add_subdirectory(tools)
if(INTERPLAY_FUZZ)
  add_subdirectory(fuzz)
endif()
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
