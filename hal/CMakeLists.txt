# hal: small interfaces, value types and the file formats read at start-up; links algo only
# (plus the parsing libraries for those formats).
find_package(tomlplusplus REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
file(GLOB SYCLOP_HAL_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(syclop_hal ${SYCLOP_HAL_SOURCES})
add_library(syclop::hal ALIAS syclop_hal)
target_include_directories(syclop_hal PUBLIC include)
# toml++ is public: toml_text.hpp gives the TOML readers above hal (the daemon configuration)
# the same parse and error positions.
target_link_libraries(syclop_hal PUBLIC syclop::algo Threads::Threads tomlplusplus::tomlplusplus
                      PRIVATE tinyobjloader::tinyobjloader PNG::PNG ZLIB::ZLIB)
