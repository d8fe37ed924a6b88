# A tiny downstream project: proves find_package(afm) + afm::afm work from an install.
cmake_minimum_required(VERSION 3.25)
project(afm_consumer LANGUAGES CXX)
find_package(afm REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE afm::afm)
