# hal: small interfaces, value types and file formats read at start-up; links algo only.
find_package(tomlplusplus REQUIRED)
add_library(syclop_hal
  src/sensor_file.cpp
  src/text_parse.cpp
)
add_library(syclop::hal ALIAS syclop_hal)
target_include_directories(syclop_hal PUBLIC include)
target_link_libraries(syclop_hal PUBLIC syclop::algo PRIVATE tomlplusplus::tomlplusplus)
