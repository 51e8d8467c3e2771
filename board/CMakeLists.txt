# board: what the robot runs besides the programs - configuration, sensor, map, its image base,
# the systemd unit, the udev and network files, the CAN description - installed where a Debian
# system expects them, and the arm64 package made from it all (`cpack` in the cross build:
# build/cross-arm64/syclop_<version>_arm64.deb). board/README.md says what each file does.

# The image base of the installed map and sensor, built like `syclop base build` on a host; the
# cross build runs its own arm64 syclop under qemu-user, so the base in the package comes from
# the very code that reads it on the robot.
set(syclop_base ${CMAKE_CURRENT_BINARY_DIR}/paper-lab.base)
add_custom_command(
  OUTPUT ${syclop_base}
  COMMAND ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:syclop> base build
          --sensor ${CMAKE_CURRENT_SOURCE_DIR}/sensors/syclop-paper.toml
          --map ${CMAKE_CURRENT_SOURCE_DIR}/maps/paper-lab -o ${syclop_base}
  DEPENDS syclop ${CMAKE_CURRENT_SOURCE_DIR}/sensors/syclop-paper.toml
          ${CMAKE_CURRENT_SOURCE_DIR}/maps/paper-lab/landmarks.csv
  COMMENT "Image base of maps/paper-lab for sensors/syclop-paper.toml"
  VERBATIM)
add_custom_target(syclop_board_base ALL DEPENDS ${syclop_base})

include(GNUInstallDirs)
install(TARGETS syclopd syclop syclop_decode RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# /etc/syclop: the configuration and the data it names (paths relative to syclopd.toml).
set(syclop_etc /etc/syclop)  # the unit and the docs name it: not moved by the prefix
install(FILES config/syclopd.toml DESTINATION ${syclop_etc})
install(FILES sensors/syclop-paper.toml DESTINATION ${syclop_etc}/sensors)
install(FILES maps/paper-lab/landmarks.csv maps/paper-lab/scene.obj maps/paper-lab/scene.mtl
        DESTINATION ${syclop_etc}/maps/paper-lab)
install(FILES ${syclop_base} DESTINATION ${syclop_etc}/maps/paper-lab RENAME base.bin)

# Vendor files of systemd and udev (an administrator overrides them in /etc).
install(FILES systemd/syclopd.service DESTINATION /lib/systemd/system)
install(FILES systemd/80-can0.network systemd/80-can0.link DESTINATION /lib/systemd/network)
install(FILES udev/90-syclop-camera.rules DESTINATION /lib/udev/rules.d)

# Documentation: the integrator's pages and the drive controller's side of the bus.
set(syclop_doc ${CMAKE_INSTALL_DATADIR}/doc/syclop)
install(FILES README.md DESTINATION ${syclop_doc}/board)
install(FILES can/syclop.dbc can/README.md DESTINATION ${syclop_doc}/can)
# The unit's drop-in for the UDP pose stream: an example, as the stream is off by default.
install(FILES systemd/udp-output.conf DESTINATION ${syclop_doc}/examples)
install(FILES raspberrypi/README.md raspberrypi/config.txt raspberrypi/syclopd-rpi.toml.example
        DESTINATION ${syclop_doc}/raspberrypi)

# The Debian package. Its dependencies are the shared libraries the programs link, as
# dpkg-shlibdeps finds them (for arm64 through the multiarch packages the cross build uses).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME syclop)
set(CPACK_PACKAGE_CONTACT "SYCLOP firmware team <syclop@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "SYCLOP absolute localization: omnidirectional camera to pose on CAN")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "syclopd grabs a frame on each trigger, matches its landmarks against a flashed image base,
 solves the 6-DOF pose and sends it over SocketCAN; with the host tools (syclop, syclop-decode),
 the calibrated sensor, the map, its image base, the systemd unit and the CAN description.")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
if(CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
endif()
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/conffiles ${CMAKE_CURRENT_SOURCE_DIR}/debian/postinst
    ${CMAKE_CURRENT_SOURCE_DIR}/debian/prerm ${CMAKE_CURRENT_SOURCE_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
include(CPack)
