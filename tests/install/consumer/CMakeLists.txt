# The consumer project of tests/install: what a user of the installed package writes.
cmake_minimum_required(VERSION 3.22)
project(rigidsweep_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(rigidsweep REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE rigidsweep::rigidsweep)
