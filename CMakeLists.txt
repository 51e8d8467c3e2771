# SYCLOP localization: top-level build. Layers link one way: app -> drivers -> hal -> algo.
cmake_minimum_required(VERSION 3.25)
project(syclop VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SYCLOP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SYCLOP_BUILD_BENCHMARKS "Build the Google Benchmark targets" OFF)
option(SYCLOP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

if(SYCLOP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wpedantic -Werror=return-type)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

add_subdirectory(algo)
add_subdirectory(hal)
add_subdirectory(drivers)
add_subdirectory(app)
add_subdirectory(board)

if(SYCLOP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
