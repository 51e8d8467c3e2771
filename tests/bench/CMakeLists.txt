# Google Benchmark targets: built by the release preset, run by hand (never by ctest).
find_package(benchmark REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE syclop::hal benchmark::benchmark_main)
  target_compile_definitions(${name} PRIVATE SYCLOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
