# Cross-compiling for arm64 (the usual kiosk board) with Debian's multiarch toolchain:
# crossbuild-essential-arm64 and the :arm64 development packages installed beside the amd64 system,
# so there is no sysroot: the cross gcc finds /usr/include/aarch64-linux-gnu and
# /usr/lib/aarch64-linux-gnu itself, and CMake finds the packages' config files there through
# CMAKE_LIBRARY_ARCHITECTURE (detected from the compiler). scripts/cross_test.sh uses it.
#
# Test programs (gtest_discover_tests at build time, add_test) run through qemu-user when it is
# installed; the loader and libraries they need are the :arm64 ones of the same root.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
# The arm64 .pc files (a plain pkg-config would answer with the amd64 ones, or none).
set(PKG_CONFIG_EXECUTABLE aarch64-linux-gnu-pkg-config CACHE FILEPATH "pkg-config for arm64")

find_program(ENVMAP_QEMU_AARCH64 NAMES qemu-aarch64-static qemu-aarch64)
if(ENVMAP_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${ENVMAP_QEMU_AARCH64})
endif()
