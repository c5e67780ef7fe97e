# A project that uses the installed bbn package:
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=/usr/local && cmake --build build-example
cmake_minimum_required(VERSION 3.20)
project(bbn_consumer LANGUAGES CXX)
find_package(bbn CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE bbn::bbn)
