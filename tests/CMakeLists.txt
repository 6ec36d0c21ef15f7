include(GoogleTest)

add_executable(interplay_tests
  test_geometry.cpp
  test_map_builder.cpp
  test_osm_loader.cpp
  test_json_map.cpp
  test_lane_matching.cpp
  test_routes.cpp
  test_route_relations.cpp
  test_map_report.cpp
  test_shared_map_relations.cpp
  test_random.cpp
  test_resample.cpp
  test_weight.cpp
  test_action_model.cpp
  test_config.cpp
  test_propagate.cpp
  test_scene_filter.cpp
  test_scene_predictor.cpp
  test_prediction_io.cpp
  test_simulator.cpp
  test_paper_scenes.cpp
  test_metrics.cpp
  test_baselines.cpp
  test_tracks.cpp
  test_evaluation.cpp
  test_related_agents.cpp
  test_scaling.cpp
  test_engine.cpp
  reference_propagate.cpp
  test_support.cpp
)
target_link_libraries(interplay_tests PRIVATE interplay::engine TBB::tbb GTest::gtest GTest::gtest_main
                                              nlohmann_json::nlohmann_json interplay_warnings)
# Tests that read ../shared/data skip (with a message) when it is absent.
target_compile_definitions(interplay_tests PRIVATE
  INTERPLAY_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
  INTERPLAY_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(interplay_tests DISCOVERY_TIMEOUT 60)

# The command-line program, end to end.
add_test(NAME cli.map COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:interplay>)
# The plotting script of `interplay reproduce` (skips when /usr/bin/python3 has no matplotlib).
add_test(NAME plot.reproduce COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_plot_reproduce.sh)
# The scaling driver end to end on a tiny grid (JSON, CSV, plot when matplotlib is there).
add_test(NAME cli.scale COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_scale_cli.sh $<TARGET_FILE:interplay>)

# The embedding interfaces: the C ABI from a C program, the reference output for the pytest suite,
# and an external consumer project built against `cmake --install` into a temporary prefix.
enable_language(C)
add_executable(interplay_c_api_test test_c_api.c)
set_target_properties(interplay_c_api_test PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(interplay_c_api_test PRIVATE -Wall -Wextra -Wpedantic $<$<BOOL:${INTERPLAY_WERROR}>:-Werror>)
target_link_libraries(interplay_c_api_test PRIVATE interplay::interplay m)
add_test(NAME c_api COMMAND interplay_c_api_test)

add_executable(interplay_api_reference api_reference.cpp)
target_link_libraries(interplay_api_reference PRIVATE interplay::engine nlohmann_json::nlohmann_json interplay_warnings)

add_test(NAME consumer.find_package
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/consumer
          ${CMAKE_COMMAND})
