# algo: the method itself. Plain C++20 on Eigen; no OS calls, no I/O.
add_library(syclop_algo
  src/camera.cpp
  src/exact_model.cpp
  src/sensor.cpp
  src/virtual_model.cpp
)
add_library(syclop::algo ALIAS syclop_algo)
target_include_directories(syclop_algo PUBLIC include)
target_link_libraries(syclop_algo PUBLIC Eigen3::Eigen)
