#!/bin/sh
# A cheap arm64 check without qemu, packages or a chroot: compiles (no link) the geometry library and
# its suites with Debian's cross compiler (g++-aarch64-linux-gnu) under the project's warning set
# and -Werror, against this machine's headers of the header-only or arch-independent dependencies
# (GLM, Highway, GoogleTest, libpng, zlib). It catches what breaks only on arm64 at compile time
# (code under #if defined(__x86_64__), unused helpers there, NEON-target code of Highway); the full
# cross build and qemu run stay scripts/cross_test.sh (scripts/dev cross-test arm64).
#
#   scripts/cross_compile_check.sh [FILE...]   (default: daemon/geometry/src/*.cpp tests/geometry/*.cpp)
set -eu
repo=$(cd "$(dirname "$0")/.." && pwd)
cxx=${CXX_AARCH64:-aarch64-linux-gnu-g++}
command -v "$cxx" >/dev/null || { echo "no $cxx: apt-get install g++-aarch64-linux-gnu" >&2; exit 2; }
# The warning set of every target (CMakeLists.txt, envmap_warnings), read rather than repeated.
warnings=$(sed -n '/target_compile_options(envmap_warnings INTERFACE/,/)/p' "$repo/CMakeLists.txt" |
  grep -o -- '-W[a-z0-9=+-]*' | tr '\n' ' ')
[ -n "$warnings" ] || { echo "no warning set found in CMakeLists.txt" >&2; exit 2; }
# Only the dependencies' own headers, not the host's C library: a directory of links to them.
deps=$(mktemp -d)
trap 'rm -rf "$deps"' EXIT
for h in glm hwy gtest gmock png.h pngconf.h pnglibconf.h libpng16 zlib.h zconf.h; do
  [ -e "/usr/include/$h" ] || { echo "missing /usr/include/$h (its -dev package)" >&2; exit 2; }
  ln -s "/usr/include/$h" "$deps/$h"
done
cd "$repo"
[ $# -gt 0 ] || set -- daemon/geometry/src/*.cpp tests/geometry/*.cpp
failed=0
for f in "$@"; do
  # shellcheck disable=SC2086 # the warning flags are words
  if ! "$cxx" -std=c++20 -O1 -ffp-contract=off -DGLM_ENABLE_EXPERIMENTAL -DNDEBUG $warnings -Werror \
    -isystem "$deps" -Idaemon/geometry/include -Idaemon/geometry/src -Icommon/include -Itests/support \
    -DENVMAP_SOURCE_DIR="\"$repo\"" -DENVMAP_TEST_OUTPUT_DIR="\"/tmp\"" -c "$f" -o /dev/null; then
    echo "FAILED: $f" >&2
    failed=$((failed + 1))
  fi
done
[ "$failed" -eq 0 ] || { echo "$failed of $# files fail to cross-compile for aarch64" >&2; exit 1; }
echo "$# files cross-compile for aarch64 with -Werror"
