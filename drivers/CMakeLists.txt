# drivers: Linux implementations of the hal interfaces (V4L2, libcamera, libgpiod, SocketCAN,
# systemd). Only app links them.
add_library(syclop_drivers INTERFACE)
add_library(syclop::drivers ALIAS syclop_drivers)
target_link_libraries(syclop_drivers INTERFACE syclop::hal)
