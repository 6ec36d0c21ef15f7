add_executable(interplay interplay_main.cpp cli_common.cpp eval_command.cpp scale_command.cpp)
target_link_libraries(interplay PRIVATE interplay::engine CLI11::CLI11 nlohmann_json::nlohmann_json
                                        interplay_warnings)
target_compile_definitions(interplay PRIVATE INTERPLAY_PLOT_SCRIPT="${CMAKE_SOURCE_DIR}/tools/plot_reproduce.py")
target_compile_definitions(interplay PRIVATE INTERPLAY_PLOT_SCALE_SCRIPT="${CMAKE_SOURCE_DIR}/tools/plot_scale.py")
