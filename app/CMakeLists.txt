# app: the firmware (syclopd) and the host tools (syclop); the only place that picks drivers.
find_package(CLI11 REQUIRED)
file(GLOB SYCLOP_CLI_SOURCES CONFIGURE_DEPENDS syclop/*.cpp)
add_executable(syclop ${SYCLOP_CLI_SOURCES})
target_link_libraries(syclop PRIVATE syclop::drivers CLI11::CLI11)
