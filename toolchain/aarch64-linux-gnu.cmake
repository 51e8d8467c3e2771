# Cross build for 64-bit Arm Linux (Raspberry Pi 4/5, the emulated board) with Debian's cross
# compiler and the arm64 libraries installed beside the host's by Debian multiarch
# (toolchain/packages-cross.txt); arm64 programs run on the build machine under qemu-user.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# Multiarch needs no sysroot: the arm64 libraries and their CMake packages are under
# /usr/lib/aarch64-linux-gnu, which this makes the first place find_library and find_package look.
# The host's own libraries are under /usr/lib/x86_64-linux-gnu and are never searched.
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
# libcamera's arm64 -dev files are unpacked into a folder of their own by toolchain/deps.sh
# (packages-cross-libcamera-dev.txt: the package is not Multi-Arch); without them the cross build
# has no libcamera driver.
set(ENV{PKG_CONFIG_LIBDIR}
    "/opt/syclop/arm64-libcamera-dev/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")

# ctest (and gtest_discover_tests, at build time) run arm64 programs through this, with the
# arm64 loader and libraries of Debian multiarch (/lib/aarch64-linux-gnu), as on the board. Not
# with `-L /usr/aarch64-linux-gnu` (the cross compiler's own glibc, 2.36-8cross1): under this qemu
# its threads never start - a two-thread std::thread program spins for ever.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static)
