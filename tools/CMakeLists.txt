# The page of `interplay view` (tools/view/): its HTML, script and style are compiled into the
# program, so that the binary writes the same complete page wherever it is run from, with no
# source tree beside it, and a page always matches the program that wrote it.
set(_view_assets ${CMAKE_CURRENT_SOURCE_DIR}/view/view.html ${CMAKE_CURRENT_SOURCE_DIR}/view/view.js
                 ${CMAKE_CURRENT_SOURCE_DIR}/view/view.css)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/view_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DHTML=${CMAKE_CURRENT_SOURCE_DIR}/view/view.html -DSCRIPT=${CMAKE_CURRENT_SOURCE_DIR}/view/view.js
          -DSTYLE=${CMAKE_CURRENT_SOURCE_DIR}/view/view.css -DOUT=${CMAKE_CURRENT_BINARY_DIR}/view_assets.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/view/embed_assets.cmake
  DEPENDS ${_view_assets} ${CMAKE_CURRENT_SOURCE_DIR}/view/embed_assets.cmake
  COMMENT "Embedding the view page (tools/view/)")
# The assets are longer than the 64 KiB that ISO C++ guarantees for a string literal; GCC and
# Clang take any length.
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/view_assets.cpp PROPERTIES COMPILE_OPTIONS -Wno-overlength-strings)

add_executable(interplay interplay_main.cpp cli_common.cpp eval_command.cpp fit_command.cpp scale_command.cpp view_command.cpp
                         view_page.cpp ${CMAKE_CURRENT_BINARY_DIR}/view_assets.cpp)
target_link_libraries(interplay PRIVATE interplay::engine interplay::cluster CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb
                                        interplay_warnings)
target_compile_definitions(interplay PRIVATE INTERPLAY_PLOT_SCRIPT="${CMAKE_SOURCE_DIR}/tools/plot_reproduce.py")
target_compile_definitions(interplay PRIVATE INTERPLAY_PLOT_SCALE_SCRIPT="${CMAKE_SOURCE_DIR}/tools/plot_scale.py")
