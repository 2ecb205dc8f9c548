#!/bin/sh
# The installed client library as a consumer sees it: `cmake --install` of the build tree into a
# DESTDIR, then a program built with pkg-config and one built with find_package(envmapd_client),
# each against that staging tree only (nothing from the source tree or the build tree), and run.
# The staged prefix is /usr, as in the Debian package: a pkg-config file that named the prefix of
# the build (the old bug: /usr/local) would point outside the staging tree and fail here.
#   install_consumer_test.sh BUILD_DIR SOURCE_DIR
# CXXFLAGS, when set, are the flags the library was built with (a sanitizer build's -fsanitize=...):
# both consumers are compiled with them.
set -eu
build=$1
source=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/envmapd-consumer.XXXXXX")
trap 'rm -rf "$work"' EXIT
stage=$work/stage

DESTDIR=$stage cmake --install "$build" --prefix /usr >"$work/install.log"
pc=$(find "$stage" -name envmapd-client.pc)
[ -n "$pc" ] || { echo "no envmapd-client.pc installed"; exit 1; }
libdir=$(dirname "$(find "$stage" -name 'libenvmapd-client.so' | head -n 1)")
grep -q '^prefix=${pcfiledir}' "$pc" || { echo "the .pc file names a fixed prefix:"; cat "$pc"; exit 1; }

# pkg-config, from the staged .pc only.
export PKG_CONFIG_PATH="$(dirname "$pc")" PKG_CONFIG_LIBDIR=/nonexistent
cflags=$(pkg-config --cflags envmapd-client)
libs=$(pkg-config --libs envmapd-client)
case "$cflags $libs" in
  *"$stage"*) ;;
  *) echo "pkg-config paths are not in the staging tree: $cflags $libs"; exit 1 ;;
esac
# shellcheck disable=SC2086 # word splitting of the flags is intended
c++ ${CXXFLAGS:-} -o "$work/pc-consumer" "$source/tests/packaging/consumer/consumer.cpp" $cflags $libs
LD_LIBRARY_PATH=$libdir "$work/pc-consumer" >"$work/pc.out"
grep -q '^tcp 127.0.0.1:7000 ' "$work/pc.out" || { cat "$work/pc.out"; exit 1; }

# CMake, from the staged package config only.
cmake -S "$source/tests/packaging/consumer" -B "$work/cmake-consumer" -G Ninja -DCMAKE_CXX_COMPILER="$(command -v c++)" -DCMAKE_MAKE_PROGRAM="$(command -v ninja)" \
  -DCMAKE_PREFIX_PATH="$stage/usr" -DCMAKE_FIND_USE_SYSTEM_ENVIRONMENT_PATH=OFF -DCMAKE_FIND_USE_CMAKE_SYSTEM_PATH=OFF >"$work/cmake.log" ||
  { cat "$work/cmake.log"; exit 1; }
cmake --build "$work/cmake-consumer" >>"$work/cmake.log" || { cat "$work/cmake.log"; exit 1; }
LD_LIBRARY_PATH=$libdir "$work/cmake-consumer/consumer" >"$work/cmake.out"
grep -q '^tcp 127.0.0.1:7000 ' "$work/cmake.out" || { cat "$work/cmake.out"; exit 1; }
echo "pkg-config and CMake consumers built and ran against $stage"
