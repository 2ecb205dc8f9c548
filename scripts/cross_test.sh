#!/usr/bin/env bash
# arm64, the usual kiosk board, from an amd64 machine: a Debian 12 amd64 root (debootstrap minbase,
# cached) with the arm64 architecture added, Debian's multiarch cross toolchain
# (crossbuild-essential-arm64) and the :arm64 build dependencies of debian/control, then inside it
# (systemd-nspawn, no boot):
#
#   1. the Debian packages, cross-built: dpkg-buildpackage -a arm64 -Pcross,nocheck -b, into
#      WORK_DIR/deb; each arch-dependent package must say arm64 and carry AArch64 ELF programs;
#   2. the suites that need no GL (geometry, io, protocol, kiosk with its fakes, the client against a
#      scripted peer), cross-compiled with cmake/toolchains/aarch64-linux-gnu.cmake and -Werror, and
#      run under qemu-user (qemu-aarch64-static; the loader and libraries are the root's :arm64 ones).
#
#   scripts/cross_test.sh arm64 WORK_DIR     (scripts/dev cross-test arm64; WORK_DIR out/cross-arm64)
#
# WORK_DIR keeps the root, apt's downloads, a ccache, the packages and the test build between runs, so
# a second run installs nothing, rebuilds the packages only when a tracked file changed (from the
# ccache) and recompiles only the suites' changed sources. The root is re-provisioned when
# debian/control or the package list below changes. The arm64 programs run through qemu named explicitly (the CMake
# emulator, debian/rules' help2man wrapper), so the host needs no binfmt_misc registration. Needs root,
# debootstrap, systemd-container and a Debian mirror: the one the host's apt installs bookworm and
# bookworm-security from (scripts/debian_mirror.py reads /etc/apt's sources, both formats), or
# ENVMAP_DEBIAN_MIRROR and ENVMAP_DEBIAN_SECURITY_MIRROR.
set -euo pipefail
arch=${1:?usage: cross_test.sh ARCH WORK_DIR}
work=$(realpath -m "${2:?usage: cross_test.sh ARCH WORK_DIR}")
repo=$(realpath "$(dirname "$0")/..")
case "$arch" in
  arm64) triplet=aarch64-linux-gnu qemu=qemu-aarch64-static ;;
  *) echo "cross_test.sh: only arm64 is supported (asked for '$arch')" >&2; exit 2 ;;
esac
mirror=${ENVMAP_DEBIAN_MIRROR:-$(python3 "$repo/scripts/debian_mirror.py" bookworm)}
security=${ENVMAP_DEBIAN_SECURITY_MIRROR:-$(python3 "$repo/scripts/debian_mirror.py" bookworm-security)}
jobs=${JOBS:-$(nproc)}
root=$work/root
mkdir -p "$work/archives" "$work/ccache" "$work/build"
start=$(date +%s)

step() { printf '\n== %s (%ss)\n' "$*" "$(($(date +%s) - start))"; }
fail() { echo "FAIL: $*" >&2; exit 1; }

# Build tools of the root (amd64) and the test suites' :arm64 libraries (not in Build-Depends: the
# package build has no tests). debian/control's Build-Depends come from apt-get build-dep.
root_packages=(
  crossbuild-essential-"$arch" dpkg-dev debhelper ccache qemu-user-static ninja-build cmake
  libgtest-dev:"$arch" libgmock-dev:"$arch"
  systemd  # systemd-analyze, -sysusers, -tmpfiles, -socket-activate for the kiosk suite's unit checks
)

# The same tricks as scripts/system_test.sh for hosts whose PID 1 is not systemd (a build container):
# no registration with machined, no scope, and a tmpfs for nspawn's propagation directory.
# --pipe: the command's output as it is (no console pty turning "\n" into "\r\n").
nspawn=(systemd-nspawn -q --pipe --register=no --keep-unit -D "$root" --resolv-conf=copy-host
  --bind-ro="$repo:/src" --bind="$work/archives:/var/cache/apt/archives"
  --bind="$work/ccache:/ccache" --bind="$work/build:/build"
  --setenv=CCACHE_DIR=/ccache --setenv=DEBIAN_FRONTEND=noninteractive --setenv=LANG=C.UTF-8)
if ! findmnt -n -o FSTYPE --target /run/systemd/nspawn 2>/dev/null | grep -q tmpfs; then
  mkdir -p /run/systemd/nspawn
  mount -t tmpfs -o mode=0755 envmapd-nspawn /run/systemd/nspawn
fi
inside() { "${nspawn[@]}" "$@"; }

# Removes a root that an interrupted debootstrap may have left with /proc or /dev mounted inside:
# unmount those first, and never let rm cross into another file system.
remove_root() {
  { findmnt -n -r -o TARGET | grep -E "^$root(/|\$)" || true; } | sort -r | while read -r m; do umount -l "$m"; done
  rm -rf --one-file-system "$root"
}

if [ ! -e "$root/.envmap-debootstrap-done" ]; then
  step "debootstrap a minimal Debian 12 amd64 root into $root ($mirror)"
  remove_root
  debootstrap --variant=minbase bookworm "$root" "$mirror" >"$work/debootstrap.log" 2>&1 ||
    { tail -20 "$work/debootstrap.log"; fail "debootstrap (log: $work/debootstrap.log)"; }
  touch "$root/.envmap-debootstrap-done"
fi

# What the root was provisioned from; unchanged, apt is not asked again (no network on a cached run).
stamp=$( { cat "$repo/debian/control"; printf '%s\n' "${root_packages[@]}" "$mirror" "$security"; } | sha256sum | cut -d' ' -f1)
if [ "$(cat "$root/.envmap-provisioned" 2>/dev/null)" != "$stamp" ]; then
  step "add $arch, install the cross toolchain and the :$arch build dependencies"
  cat >"$root/etc/apt/sources.list" <<EOF
deb $mirror bookworm main
deb $mirror bookworm-updates main
deb $security bookworm-security main
EOF
  inside sh -ec "
    dpkg --add-architecture $arch
    apt-get update -q
    apt-get install -y -q --no-install-recommends ${root_packages[*]}
    apt-get build-dep -y -q --no-install-recommends -a $arch -P cross,nocheck /src
    # ccache's masquerade links for the cross compilers (crossbuild-essential installed them after ccache)
    update-ccache-symlinks" >"$work/provision.log" 2>&1 ||
    { tail -30 "$work/provision.log"; fail "provisioning the root (log: $work/provision.log)"; }
  echo "$stamp" >"$root/.envmap-provisioned"
fi

# The tracked files as they are now (content, not commit), and the root they are built in: the same
# twice means the packages in WORK_DIR/deb are already these sources' (ENVMAP_CROSS_REBUILD=1 forces).
sources=$( { (cd "$repo" && git ls-files -z | xargs -0 sha256sum 2>&1 || true); echo "$stamp"; } | sha256sum | cut -d' ' -f1)
if [ "${ENVMAP_CROSS_REBUILD:-0}" = 1 ] || [ "$(cat "$work/deb/.sources" 2>/dev/null)" != "$sources" ]; then
  step "dpkg-buildpackage -a $arch -Pcross,nocheck -b (into $work/deb)"
  # A copy of the tracked files, like scripts/dev package; the package build writes next to it.
  # ccache's links come first in PATH, so what did not change compiles from the cache.
  rm -rf "$work/build/pkg" "$work/deb"
  mkdir -p "$work/build/pkg/envmapd" "$work/deb"
  (cd "$repo" && git ls-files -z | xargs -0 cp -P --parents -t "$work/build/pkg/envmapd")
  inside --chdir=/build/pkg/envmapd --setenv=PATH=/usr/lib/ccache:/usr/sbin:/usr/bin:/sbin:/bin \
    --setenv=DEB_BUILD_OPTIONS="nocheck parallel=$jobs" \
    dpkg-buildpackage -a "$arch" -Pcross,nocheck -b -us -uc >"$work/dpkg-buildpackage.log" 2>&1 ||
    { tail -40 "$work/dpkg-buildpackage.log"; fail "dpkg-buildpackage (log: $work/dpkg-buildpackage.log)"; }
  mv "$work/build/pkg"/*.deb "$work/build/pkg"/*.changes "$work/build/pkg"/*.buildinfo "$work/deb/"
  echo "$sources" >"$work/deb/.sources"
else
  step "the packages in $work/deb are these sources' (ENVMAP_CROSS_REBUILD=1 rebuilds them)"
fi
ls -l "$work/deb"
for deb in "$work/deb"/*.deb; do
  a=$(dpkg-deb -f "$deb" Architecture)
  [ "$a" = "$arch" ] || [ "$a" = all ] || fail "$(basename "$deb") is for $a, not $arch"
done
# The programs are AArch64 (dpkg-deb -x, then the root's cross readelf).
rm -rf "$work/build/unpacked" && mkdir -p "$work/build/unpacked"
# The client library's package and soname follow the version (libenvmapd-client0.4, .so.0.4 while
# the major version is 0): read from the packages, not written here.
for deb in "$work/deb"/envmapd_*_"$arch".deb "$work/deb"/envmapd-tools_*_"$arch".deb \
  "$work/deb"/libenvmapd-client[0-9]*_"$arch".deb; do
  [ -f "$deb" ] || fail "no package matches $deb"
  dpkg-deb -x "$deb" "$work/build/unpacked"
done
soname=$(cd "$work/build/unpacked/usr/lib/$triplet" && ls libenvmapd-client.so.* | awk '{ print length, $0 }' | sort -n | head -1 | cut -d' ' -f2)
[ -n "$soname" ] || fail "no libenvmapd-client.so.* in the client library's package"
for f in usr/bin/envmapd usr/bin/envmap-render usr/bin/envmapctl "usr/lib/$triplet/$soname"; do
  machine=$(inside "$triplet-readelf" -h "/build/unpacked/$f" | sed -n 's/^ *Machine: *//p')
  echo "$f: $machine"
  [ "$machine" = AArch64 ] || fail "$f is '$machine', not AArch64"
done
# Lintian, as scripts/dev package runs it: the pedantic report shown, the default level must be clean.
lintian --info --display-info --pedantic "$work/deb"/*.changes || true
lintian "$work/deb"/*.changes || fail "lintian on the $arch packages"

step "cross-compile the suites that need no GL (cmake/toolchains/$triplet.cmake, -Werror)"
# One executable per test file (tests/CMakeLists.txt); these link no GL library.
suites=()
for f in "$repo"/tests/{geometry,io,protocol,kiosk}/*_test.cpp "$repo"/tests/client/client_fake_peer_test.cpp; do
  suites+=("$(basename "$f" .cpp)")
done
inside cmake -S /src -B /build/tests -G Ninja -DCMAKE_TOOLCHAIN_FILE=/src/cmake/toolchains/$triplet.cmake \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DENVMAP_WERROR=ON -DENVMAP_BUILD_BENCH=OFF \
  -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >"$work/cmake.log" 2>&1 ||
  { tail -30 "$work/cmake.log"; fail "cmake configure (log: $work/cmake.log)"; }
inside cmake --build /build/tests -j "$jobs" --target "${suites[@]}" >"$work/build.log" 2>&1 ||
  { grep -B2 -A8 -m5 'error' "$work/build.log" || tail -40 "$work/build.log"; fail "cross build of the suites (log: $work/build.log)"; }

step "run ${#suites[@]} suites under $qemu"
inside --chdir=/build/tests /src/scripts/cross_run_suites.sh "$qemu" "$jobs" "${suites[@]}" ||
  fail "suites under $qemu (logs: $work/build/tests/cross-logs)"
echo "cross test ($arch) passed in $(($(date +%s) - start)) s"
