# algo: the method itself. Plain C++20 on Eigen; no OS calls, no I/O.
file(GLOB SYCLOP_ALGO_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(syclop_algo ${SYCLOP_ALGO_SOURCES})
add_library(syclop::algo ALIAS syclop_algo)
target_include_directories(syclop_algo PUBLIC include)
target_link_libraries(syclop_algo PUBLIC Eigen3::Eigen)
