# A controller plugin built from outside against limbwave's core only (tests/consumer/run.cmake
# builds it against the installed package and against the build tree).
cmake_minimum_required(VERSION 3.25)
project(limbwave_consumer_plugin LANGUAGES CXX)
find_package(limbwave REQUIRED COMPONENTS core)
# The core component must not pull in the simulator's dependencies.
if(TARGET limbwave::sim OR OpenCV_FOUND OR BULLET_FOUND OR yaml-cpp_FOUND)
  message(FATAL_ERROR "find_package(limbwave COMPONENTS core) loaded the sim component or its dependencies")
endif()
limbwave_add_controller(consumer-hold SOURCES hold.cpp)
