# A tiny project built against the limbwave package, installed or in its build tree (run.cmake drives it).
cmake_minimum_required(VERSION 3.25)
project(limbwave_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(limbwave REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE limbwave::core limbwave::sim)
