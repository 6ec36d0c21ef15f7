# An external project that embeds interplay through its installed CMake package: one C++ and one
# C program, each linking the single target interplay::interplay.
cmake_minimum_required(VERSION 3.22)
project(interplay_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(interplay 0.1 REQUIRED)

add_executable(consumer_cpp main.cpp)
target_compile_options(consumer_cpp PRIVATE -Wall -Wextra -Wpedantic -Werror)
target_link_libraries(consumer_cpp PRIVATE interplay::interplay)

add_executable(consumer_c main.c)
target_compile_options(consumer_c PRIVATE -Wall -Wextra -Wpedantic -Werror)
target_link_libraries(consumer_c PRIVATE interplay::interplay)
