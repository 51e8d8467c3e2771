# hal: the hardware interfaces the firmware's loop is written against (frame source, trigger,
# pose sink, clock, watchdog, log, localizer) and their host implementations (replay from
# files, timer trigger, candump log), plus the loader that assembles a localizer from its
# files. Two libraries of its own sit below it:
#   formats/  the files the programs read and write (sensor, map, floor plan, image, image
#             base, pattern, camera, truth), the whole-file reader and the atomic writer
#   can/      the CAN wire protocol (frames, encoder/decoder, group verifier, candump log)
# hal links both and algo; drivers link hal; nothing here links a driver.
add_subdirectory(formats)
add_subdirectory(can)
file(GLOB SYCLOP_HAL_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(syclop_hal ${SYCLOP_HAL_SOURCES})
add_library(syclop::hal ALIAS syclop_hal)
target_include_directories(syclop_hal PUBLIC include)
target_link_libraries(syclop_hal PUBLIC syclop::can syclop::formats syclop::algo Threads::Threads)
