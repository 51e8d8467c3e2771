# can: the pose on the CAN bus (board/can/README.md, board/can/syclop.dbc): frame layout,
# encoder and decoder, the group verifier a drive controller runs, and the candump text log.
# No socket here: the bus itself is a driver (drivers/src/socketcan_sink.cpp).
file(GLOB SYCLOP_CAN_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(syclop_can ${SYCLOP_CAN_SOURCES})
add_library(syclop::can ALIAS syclop_can)
target_include_directories(syclop_can PUBLIC include)
target_link_libraries(syclop_can PUBLIC syclop::formats syclop::algo)
