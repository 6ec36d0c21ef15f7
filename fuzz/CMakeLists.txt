# libFuzzer targets (INTERPLAY_FUZZ=ON, Clang only), one per input interplay parses, plus random
# sequences of C ABI calls. tools/fuzz.sh configures a build with ASan + UBSan and coverage
# instrumentation (-fsanitize=fuzzer-no-link) for the whole tree and runs them; the seed corpora
# come from tools/fuzz_corpus.sh.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "INTERPLAY_FUZZ needs Clang and its libFuzzer (CXX=clang++; tools/fuzz.sh)")
endif()
function(interplay_fuzz_target name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "LIBS")
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${arg_LIBS} interplay_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
interplay_fuzz_target(fuzz_osm_map LIBS interplay::map)
interplay_fuzz_target(fuzz_json_map LIBS interplay::map)
interplay_fuzz_target(fuzz_track_csv LIBS interplay::eval)
interplay_fuzz_target(fuzz_config LIBS interplay::filter)
interplay_fuzz_target(fuzz_c_api LIBS interplay::interplay)
