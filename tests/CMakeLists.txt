include(GoogleTest)

# The helpers the suites share (tests/support/): where the shared data is and how a test skips
# without it; scripted scenes for the filter and predictor tests (header only).
add_library(interplay_test_support STATIC support/test_support.cpp)
target_include_directories(interplay_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(interplay_test_support PUBLIC GTest::gtest PRIVATE interplay_warnings)
# Tests that read ../shared/data skip (with a message) when it is absent.
target_compile_definitions(interplay_test_support PRIVATE
  INTERPLAY_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")

# One GoogleTest program per module, from tests/MODULE/, linked with the modules it USES and no
# other: as in the engine, a test that includes a header of a module it does not use does not
# compile. The uses are recorded for the include-direction check below.
function(interplay_test_suite module)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;USES")
  list(TRANSFORM arg_SOURCES PREPEND ${module}/)
  list(TRANSFORM arg_USES PREPEND interplay_ OUTPUT_VARIABLE used_targets)
  add_executable(interplay_tests_${module} ${arg_SOURCES})
  target_link_libraries(interplay_tests_${module} PRIVATE ${used_targets} interplay_test_support GTest::gtest
                                                          GTest::gtest_main nlohmann_json::nlohmann_json interplay_warnings)
  target_compile_definitions(interplay_tests_${module} PRIVATE INTERPLAY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(interplay_tests_${module} DISCOVERY_TIMEOUT 60)
  set_property(GLOBAL APPEND PROPERTY INTERPLAY_TEST_SUITES ${module})
  set_property(GLOBAL PROPERTY INTERPLAY_TEST_SUITE_${module}_USES "${arg_USES}")
endfunction()

interplay_test_suite(kernels USES kernels SOURCES
  test_random.cpp
  test_random_batch.cpp
  test_resample.cpp
  test_weight.cpp
  test_action_model.cpp)
interplay_test_suite(core USES core SOURCES
  test_geometry.cpp)
interplay_test_suite(map USES map SOURCES
  test_map_builder.cpp
  test_osm_loader.cpp
  test_json_map.cpp)
interplay_test_suite(routing USES routing SOURCES
  test_lane_matching.cpp
  test_routes.cpp
  test_route_relations.cpp
  test_map_report.cpp
  test_shared_map_relations.cpp)
# The propagate kernel against its slow reference, and the related-agents lists, run on the scene
# tables the filter builds from routes: they are here rather than in kernels/.
interplay_test_suite(filter USES filter SOURCES
  test_config.cpp
  test_propagate.cpp
  reference_propagate.cpp
  test_related_agents.cpp
  test_scene_tables_cache.cpp
  test_scene_filter.cpp)
interplay_test_suite(predict USES predict SOURCES
  test_trajectory.cpp
  test_scene_predictor.cpp
  test_mode_variants.cpp
  test_prediction_io.cpp
  test_baselines.cpp
  test_lane_cv.cpp)
# The evaluation is tested on recordings written by the simulator (sim, above eval).
interplay_test_suite(eval USES eval sim SOURCES
  test_metrics.cpp
  test_tracks.cpp
  test_evaluation.cpp
  test_eval_parts.cpp
  test_breakdown.cpp
  test_view_data.cpp
  test_fit.cpp)
interplay_test_suite(sim USES sim SOURCES
  test_simulator.cpp
  test_paper_scenes.cpp
  test_scaling.cpp)
# The processes of a run; the same program runs on three MPI ranks below (mpi.cluster).
interplay_test_suite(cluster USES cluster SOURCES
  test_cluster.cpp)
interplay_test_suite(api USES api SOURCES
  test_engine.cpp
  test_engine_threads.cpp)
# Reliability (docs/reliability.md): busy scenes beyond the joint filter's capacity, faults in
# real recordings, through the Engine, the C ABI and eval.
interplay_test_suite(reliability USES api eval sim SOURCES
  test_busy_scene.cpp
  test_faults.cpp)
# The C ABI as a C caller links it: libinterplay.so alone.
add_executable(interplay_tests_reliability_c_api reliability/test_busy_c_api.cpp)
target_link_libraries(interplay_tests_reliability_c_api PRIVATE interplay::interplay GTest::gtest GTest::gtest_main
                                                                nlohmann_json::nlohmann_json interplay_warnings)
target_compile_definitions(interplay_tests_reliability_c_api PRIVATE INTERPLAY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(interplay_tests_reliability_c_api DISCOVERY_TIMEOUT 60)
# Long runs: every shared recording back to back and a synthetic scene with vehicles entering and
# leaving, no NaN, flat RSS. ctest runs the short form (label soak, about 30 s); tools/soak.sh the
# long one (whole files and one hour).
add_executable(interplay_soak reliability/soak.cpp)
target_link_libraries(interplay_soak PRIVATE interplay_api interplay_eval interplay_sim interplay_test_support interplay_warnings)
add_test(NAME soak.short COMMAND interplay_soak --recording-seconds 20 --synthetic-seconds 300 --particles 200)
set_tests_properties(soak.short PROPERTIES LABELS "soak" TIMEOUT 600)

# The command-line program, end to end.
add_test(NAME cli.map COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/cli_test.sh $<TARGET_FILE:interplay>)
# The plotting script of `interplay reproduce` (skips when /usr/bin/python3 has no matplotlib).
add_test(NAME plot.reproduce COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_plot_reproduce.sh)
# The scaling driver end to end on a tiny grid (JSON, CSV, plot when matplotlib is there).
add_test(NAME cli.scale COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_scale_cli.sh $<TARGET_FILE:interplay>)

# `interplay view`, `eval --view` and the demo's page end to end: options, errors, no overwrite,
# a self-contained page.
add_test(NAME cli.view COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_view_cli.sh $<TARGET_FILE:interplay>)
# Every command that writes files keeps an existing one unless --force is given.
add_test(NAME cli.no_overwrite COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_no_overwrite.sh $<TARGET_FILE:interplay>)

# Under mpirun (INTERPLAY_MPI, docs/cluster.md): the cluster module's collective calls on three
# ranks; eval, fit and scale on 2 and 3 ranks against one process (eval and fit on shared
# recordings, skipped without them). Label `mpi`.
if(INTERPLAY_MPI AND MPIEXEC_EXECUTABLE)
  add_test(NAME mpi.cluster COMMAND ${MPIEXEC_EXECUTABLE} --allow-run-as-root --oversubscribe -np 3
                                    $<TARGET_FILE:interplay_tests_cluster> --gtest_filter=ClusterRanks.*)
  foreach(_command eval fit scale)
    add_test(NAME mpi.${_command} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_mpi.sh $<TARGET_FILE:interplay>
                                          ${MPIEXEC_EXECUTABLE} ${_command})
  endforeach()
  set_tests_properties(mpi.cluster mpi.eval mpi.fit mpi.scale PROPERTIES LABELS mpi SKIP_RETURN_CODE 77 TIMEOUT 300)
elseif(INTERPLAY_MPI)
  message(STATUS "interplay: mpi tests not added (no mpiexec found)")
endif()

# The embedding interfaces: the C ABI from a C program, the reference output for the pytest suite,
# and an external consumer project built against `cmake --install` into a temporary prefix.
enable_language(C)
add_executable(interplay_c_api_test api/test_c_api.c)
set_target_properties(interplay_c_api_test PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(interplay_c_api_test PRIVATE -Wall -Wextra -Wpedantic $<$<BOOL:${INTERPLAY_WERROR}>:-Werror>)
target_link_libraries(interplay_c_api_test PRIVATE interplay::interplay m)
# The compiler's report that the batched normals are vectorised (GCC; skipped for other compilers).
add_test(NAME kernels.vectorised COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kernels/check_vectorised.sh ${CMAKE_CXX_COMPILER} ${CMAKE_SOURCE_DIR})
set_tests_properties(kernels.vectorised PROPERTIES SKIP_RETURN_CODE 77 LABELS "fast;kernels")
add_test(NAME c_api COMMAND interplay_c_api_test)
# libinterplay.so exports the API only (hidden visibility, export macro, version script).
add_test(NAME api.exports COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/api/check_exports.sh $<TARGET_FILE:interplay_shared>)

add_executable(interplay_api_reference api/api_reference.cpp)
target_link_libraries(interplay_api_reference PRIVATE interplay::api nlohmann_json::nlohmann_json interplay_warnings)

add_test(NAME consumer.find_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/api/consumer/run.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/api/consumer
          ${CMAKE_COMMAND})

# The include direction, from the sources: every #include "interplay/..." in engine/, kernels/,
# tools/, bench/, tests/ and python/ against the modules and suites defined above (the same uses
# the build links); names the file, the line and the two modules of an include that runs the
# wrong way. Fast, and also catches headers that no target compiles.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  get_property(_modules GLOBAL PROPERTY INTERPLAY_MODULES)
  get_property(_suites GLOBAL PROPERTY INTERPLAY_TEST_SUITES)
  set(_layers)
  foreach(_m IN LISTS _modules)
    get_property(_folder GLOBAL PROPERTY INTERPLAY_MODULE_${_m}_FOLDER)
    get_property(_uses GLOBAL PROPERTY INTERPLAY_MODULE_${_m}_USES)
    list(JOIN _uses "," _uses)
    list(APPEND _layers --module "${_m}=${_folder}:${_uses}")
  endforeach()
  foreach(_s IN LISTS _suites)
    get_property(_uses GLOBAL PROPERTY INTERPLAY_TEST_SUITE_${_s}_USES)
    list(JOIN _uses "," _uses)
    list(APPEND _layers --suite "tests/${_s}=${_uses}")
  endforeach()
  add_test(NAME layering.includes COMMAND Python3::Interpreter ${CMAKE_SOURCE_DIR}/tools/check_includes.py
                                          ${CMAKE_SOURCE_DIR} ${_layers})
  set_tests_properties(layering.includes PROPERTIES LABELS "fast;layering")
else()
  message(STATUS "interplay: include-direction check not added (needs python3)")
endif()

# The page in a real headless Chromium (Debian's chromium, installed by tools/setup.sh), driven over
# its DevTools protocol: the DOM against the track files, the controls, no console error, no
# network request, a screenshot. Label `browser`: `ctest -L browser` runs it alone.
if(Python3_Interpreter_FOUND)
  add_test(NAME view.browser COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_view_browser.py
                                     --interplay $<TARGET_FILE:interplay> --out ${CMAKE_CURRENT_BINARY_DIR}/view_browser)
  set_tests_properties(view.browser PROPERTIES LABELS "browser" TIMEOUT 300)
else()
  message(STATUS "interplay: browser test of the view page not added (needs python3)")
endif()
