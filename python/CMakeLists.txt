# The Python module `interplay` (pybind11, Debian's pybind11-dev) for Debian's /usr/bin/python3.
# Optional: skipped with a message when pybind11 or the interpreter's headers are not found.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3 COMPONENTS Interpreter Development.Module QUIET)
set(PYBIND11_FINDPYTHON ON)
if(Python_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "interplay: Python module not built (needs pybind11-dev and python3-dev for ${Python_EXECUTABLE})")
  return()
endif()
message(STATUS "interplay: Python module for ${Python_EXECUTABLE} (pybind11 ${pybind11_VERSION})")

pybind11_add_module(interplay_python MODULE interplay_module.cpp)
set_target_properties(interplay_python PROPERTIES OUTPUT_NAME interplay
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(interplay_python PRIVATE interplay::engine interplay_warnings)

# `cmake --install` puts the module under the prefix where the interpreter looks for packages:
# lib/pythonX.Y/dist-packages for Debian's interpreter (on its sys.path for the default prefix
# /usr/local), lib/pythonX.Y/site-packages for others. Another prefix needs PYTHONPATH.
if(Python_SITEARCH MATCHES "dist-packages")
  set(_py_packages dist-packages)
else()
  set(_py_packages site-packages)
endif()
set(INTERPLAY_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/${_py_packages}"
    CACHE STRING "Where cmake --install puts the Python module, relative to the install prefix")
install(TARGETS interplay_python LIBRARY DESTINATION ${INTERPLAY_PYTHON_INSTALL_DIR} COMPONENT python)

if(INTERPLAY_BUILD_TESTS)
  # The pytest suite, with the module just built; skips when python3-pytest or numpy is missing.
  add_test(NAME python.pytest
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
            INTERPLAY_API_REFERENCE=$<TARGET_FILE:interplay_api_reference>
            INTERPLAY_SHARED_DATA_DIR=${CMAKE_SOURCE_DIR}/../shared/data
            bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_pytest.sh ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES SKIP_RETURN_CODE 77)
  # The module as installed: `cmake --install` into a temporary prefix, imported from there.
  add_test(NAME python.installed
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_installed.sh ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR}
            ${Python_EXECUTABLE} ${INTERPLAY_PYTHON_INSTALL_DIR})
endif()
