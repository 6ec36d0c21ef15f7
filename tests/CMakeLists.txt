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
