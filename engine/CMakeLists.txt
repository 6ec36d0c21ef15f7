# The engine's modules, lowest first. Each links only the modules below it (interplay_module() in
# the top-level CMakeLists.txt), so that an include that runs the wrong way does not compile.
set(INTERPLAY_ENGINE_MODULES core map routing filter predict eval sim api)
foreach(_module IN LISTS INTERPLAY_ENGINE_MODULES)
  add_subdirectory(${_module})
endforeach()
list(TRANSFORM INTERPLAY_ENGINE_MODULES PREPEND interplay_ OUTPUT_VARIABLE _module_targets)
# The processes of a run (MPI or one), for the interplay program only: not part of interplay_engine,
# so that libinterplay and the Python module do not link MPI.
add_subdirectory(cluster)

# Every module at once, for the programs, benchmarks, tests and the Python module.
add_library(interplay_engine INTERFACE)
add_library(interplay::engine ALIAS interplay_engine)
target_link_libraries(interplay_engine INTERFACE ${_module_targets})

# The embedding library: libinterplay.so with the C++ Engine (engine.hpp) and the C ABI
# (interplay_c.h). Its dependencies (TBB, pugixml, GeographicLib) are private, so consumers need
# only the installed lean headers: types.hpp, engine.hpp, error.hpp, interplay_c.h.
add_library(interplay_shared SHARED api/src/c_api.cpp)
add_library(interplay::interplay ALIAS interplay_shared)
set_target_properties(interplay_shared PROPERTIES
  OUTPUT_NAME interplay EXPORT_NAME interplay
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_include_directories(interplay_shared PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/core/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/api/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(interplay_shared PUBLIC cxx_std_20)
# Every object of every module goes in whole (the modules link each other normally, so the feature
# is set for the whole link rather than on one link item).
list(JOIN _module_targets "," _whole)
set_property(TARGET interplay_shared PROPERTY LINK_LIBRARY_OVERRIDE "WHOLE_ARCHIVE,${_whole}")
target_link_libraries(interplay_shared PRIVATE interplay_engine interplay_warnings)
# Hidden visibility keeps interplay's internals in; the version script also keeps in the standard
# library's instantiations (default visibility in libstdc++'s headers).
target_link_options(interplay_shared PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/api/libinterplay.map)
set_property(TARGET interplay_shared APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/api/libinterplay.map)

set(INTERPLAY_PUBLIC_HEADERS
  core/include/interplay/types.hpp core/include/interplay/error.hpp core/include/interplay/export.h
  api/include/interplay/engine.hpp api/include/interplay/interplay_c.h)
install(FILES ${INTERPLAY_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/interplay)
install(TARGETS interplay_shared EXPORT interplayTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/interplay)
install(EXPORT interplayTargets NAMESPACE interplay:: DESTINATION ${_cmake_dir})
include(CMakePackageConfigHelpers)
configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/interplayConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/interplayConfig.cmake INSTALL_DESTINATION ${_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/interplayConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/interplayConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/interplayConfigVersion.cmake
  DESTINATION ${_cmake_dir})
