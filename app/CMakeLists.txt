# app: the firmware (syclopd) and the host tools (syclop); the only place that picks drivers.
find_package(CLI11 REQUIRED)
add_executable(syclop
  syclop/main.cpp
  syclop/cli_common.cpp
  syclop/model_commands.cpp
)
target_link_libraries(syclop PRIVATE syclop::drivers CLI11::CLI11)
