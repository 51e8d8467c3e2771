# app: the firmware (syclopd) and the host tools (syclop, syclop-decode); the only place that
# picks drivers.
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
# cairo's PDF surface draws the printable targets (`syclop targets`): the host tool only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo cairo-pdf cairo-svg cairo-png)
file(GLOB SYCLOP_CLI_SOURCES CONFIGURE_DEPENDS syclop/*.cpp)
add_executable(syclop ${SYCLOP_CLI_SOURCES})
target_link_libraries(syclop PRIVATE syclop::drivers CLI11::CLI11 nlohmann_json::nlohmann_json
                                     PkgConfig::CAIRO)
# CLI11 is header-only and compiles its whole parser in every file that includes it: once here.
target_precompile_headers(syclop PRIVATE <CLI/CLI.hpp>)

# The firmware's loop, configuration and assembly as a library, so the tests run the very code
# the daemon runs (tests/app/syclopd); main.cpp alone makes the executable.
file(GLOB SYCLOPD_SOURCES CONFIGURE_DEPENDS syclopd/*.cpp)
list(FILTER SYCLOPD_SOURCES EXCLUDE REGEX "/main\\.cpp$")
add_library(syclopd_core STATIC ${SYCLOPD_SOURCES})
add_library(syclop::syclopd_core ALIAS syclopd_core)
target_include_directories(syclopd_core PUBLIC syclopd)
target_link_libraries(syclopd_core PUBLIC syclop::drivers PRIVATE tomlplusplus::tomlplusplus
                                                                  ${CMAKE_DL_LIBS})
add_executable(syclopd syclopd/main.cpp)
target_link_libraries(syclopd PRIVATE syclopd_core CLI11::CLI11)

# Decodes a candump log of the bus into verified groups (and errors against a truth file); its
# JSON numbers go through the same rounding helper as syclop's.
add_executable(syclop_decode syclop_decode/main.cpp syclop/locate_json.cpp)
set_target_properties(syclop_decode PROPERTIES OUTPUT_NAME syclop-decode)
target_link_libraries(syclop_decode PRIVATE syclop::hal CLI11::CLI11 nlohmann_json::nlohmann_json)
