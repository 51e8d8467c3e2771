# drivers: Linux implementations of the hal interfaces (V4L2, libcamera, libgpiod, SocketCAN, UDP,
# systemd). Only app links them. V4L2 and SocketCAN need only the kernel headers; libsystemd,
# libgpiod >= 2.1 and libcamera >= 0.3 are found with pkg-config (toolchain/packages-drivers.txt,
# packages-backports.txt). A driver whose library is missing is left out, with a message, and
# syclopd refuses a configuration that asks for it; SYCLOP_REQUIRE_DRIVERS=ON makes it an error.
option(SYCLOP_REQUIRE_DRIVERS "Fail configuration when a driver's library is missing" OFF)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD IMPORTED_TARGET libsystemd)
pkg_check_modules(GPIOD IMPORTED_TARGET libgpiod>=2.1)
pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera>=0.3)

add_library(syclop_drivers src/v4l2_camera.cpp src/socketcan_sink.cpp src/udp_output.cpp src/ip_address.cpp
                           src/fd_util.cpp src/pixel_format.cpp)
add_library(syclop::drivers ALIAS syclop_drivers)
target_include_directories(syclop_drivers PUBLIC include PRIVATE src)
target_link_libraries(syclop_drivers PUBLIC syclop::hal)

foreach(driver SYSTEMD GPIOD LIBCAMERA)
  if(${driver}_FOUND)
    message(STATUS "drivers: ${driver} ${${driver}_VERSION}")
  elseif(SYCLOP_REQUIRE_DRIVERS)
    message(FATAL_ERROR "drivers: ${driver} not found (toolchain/deps.sh drivers backports)")
  else()
    message(STATUS "drivers: ${driver} not found, its driver is left out")
  endif()
endforeach()
if(SYSTEMD_FOUND)
  target_sources(syclop_drivers PRIVATE src/systemd_watchdog.cpp)
  target_link_libraries(syclop_drivers PRIVATE PkgConfig::SYSTEMD)
  target_compile_definitions(syclop_drivers PUBLIC SYCLOP_HAVE_SYSTEMD=1)
endif()
if(GPIOD_FOUND)
  target_sources(syclop_drivers PRIVATE src/gpiod_trigger.cpp)
  target_link_libraries(syclop_drivers PRIVATE PkgConfig::GPIOD)
  target_compile_definitions(syclop_drivers PUBLIC SYCLOP_HAVE_GPIOD=1)
endif()
if(LIBCAMERA_FOUND)
  target_sources(syclop_drivers PRIVATE src/libcamera_camera.cpp)
  target_link_libraries(syclop_drivers PRIVATE PkgConfig::LIBCAMERA)
  target_compile_definitions(syclop_drivers PUBLIC SYCLOP_HAVE_LIBCAMERA=1)
endif()
