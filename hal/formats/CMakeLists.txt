# formats: every file the programs read or write, parsed and validated (errors name the file,
# the line or key, and what is wrong), and the two ways they touch the disk: one bounded
# whole-file read (text_file.hpp) and one atomic writer (atomic_file.hpp). Uses algo for the
# types it fills; no hardware.
find_package(tomlplusplus REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
file(GLOB SYCLOP_FORMATS_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(syclop_formats ${SYCLOP_FORMATS_SOURCES})
add_library(syclop::formats ALIAS syclop_formats)
target_include_directories(syclop_formats PUBLIC include)
# toml++ is public: toml_text.hpp gives the TOML readers above (the daemon configuration) the
# same parse and error positions.
target_link_libraries(syclop_formats PUBLIC syclop::algo tomlplusplus::tomlplusplus
                      PRIVATE tinyobjloader::tinyobjloader PNG::PNG ZLIB::ZLIB)
