#!/usr/bin/env bash
# The Debian packages on a minimal Debian 12 under a real systemd: a debootstrap'd root (minbase,
# cached), the packages installed with apt-get as an operator would, booted with systemd-nspawn -b
# (systemd as PID 1), then checked from inside through systemctl, journalctl and the clients:
#
#   socket activation on the first connection, READY and STATUS, a render as a member of group
#   envmapd and a refusal for a non-member, systemctl reload (SIGHUP), the watchdog restarting a
#   SIGSTOPped daemon within WatchdogSec, Restart=on-failure after a crash, systemd-analyze verify
#   and security on the installed units, remove keeping an edited configuration, purge deleting it.
#
#   scripts/system_test.sh DEB_DIR WORK_DIR     (scripts/dev system-test builds the packages first)
#
# WORK_DIR keeps the debootstrap'd base root and apt's downloads between runs; each run boots a fresh
# copy of the base. Needs root, debootstrap, systemd-container, and a Debian mirror for apt: the one the
# host's apt installs bookworm from (scripts/debian_mirror.py reads /etc/apt's sources, both
# formats), or ENVMAP_DEBIAN_MIRROR.
set -euo pipefail
debs=$(realpath "$1")
work=$(realpath -m "$2")
mkdir -p "$work/archives"
base=$work/base
root=$work/run
name=envmapd-system-test
start=$(date +%s)

step() { printf '\n== %s (%ss)\n' "$*" "$(($(date +%s) - start))"; }
fail() { echo "FAIL: $*" >&2; exit 1; }

if [ ! -x "$base/usr/bin/systemctl" ]; then
  mirror=${ENVMAP_DEBIAN_MIRROR:-$(python3 "$(dirname "$0")/debian_mirror.py" bookworm)}
  step "debootstrap a minimal Debian 12 root into $base ($mirror)"
  rm -rf "$base"
  debootstrap --variant=minbase --include=systemd,systemd-sysv,dbus bookworm "$base" "$mirror" >"$work/debootstrap.log"
fi

# Hosts whose PID 1 is not systemd (a build container): no system bus, so nspawn neither registers
# with machined nor makes a scope (--register=no --keep-unit); and /run may be a disk directory,
# from which nspawn refuses to clean its propagation directory, so it gets a tmpfs of its own.
nspawn=(systemd-nspawn -q --register=no --keep-unit)
if ! findmnt -n -o FSTYPE --target /run/systemd/nspawn 2>/dev/null | grep -q tmpfs; then
  mkdir -p /run/systemd/nspawn
  mount -t tmpfs -o mode=0755 envmapd-nspawn /run/systemd/nspawn
fi

step "a fresh copy of the base root"
rm -rf "$root"
cp -a "$base" "$root"
echo "$name" >"$root/etc/hostname"

step "apt-get install the packages (dependencies from the mirror)"
packages=()
for p in envmapd envmapd-tools libenvmapd-client0.4 python3-envmapd-client; do
  f=$(ls "$debs"/"${p}"_*.deb 2>/dev/null | head -n 1) || true
  [ -n "$f" ] || fail "no ${p}_*.deb in $debs"
  packages+=("/debs/$(basename "$f")")
done
"${nspawn[@]}" -D "$root" --bind-ro="$debs:/debs" --bind="$work/archives:/var/cache/apt/archives" \
  --resolv-conf=copy-host sh -c "apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q ${packages[*]}" \
  >"$work/install.log" 2>&1 || { tail -30 "$work/install.log"; fail "apt-get install"; }
grep -q '^envmapd:' "$root/etc/passwd" || fail "the envmapd user was not created"
[ -f "$root/etc/envmapd/envmapd.toml" ] || fail "no /etc/envmapd/envmapd.toml"

step "boot it (systemd as PID 1)"
"${nspawn[@]}" -b -D "$root" -M "$name" --console=read-only --resolv-conf=copy-host >"$work/boot.log" 2>&1 &
booted=$!
cleanup() {
  kill "$booted" 2>/dev/null || true
  wait "$booted" 2>/dev/null || true
}
trap cleanup EXIT
leader=""
for _ in $(seq 300); do
  leader=$(pgrep -P "$booted" -x systemd || true)  # nspawn's child is the container's PID 1
  [ -n "$leader" ] && break
  sleep 0.1
done
[ -n "$leader" ] || { cat "$work/boot.log"; fail "the container's systemd did not start"; }
# A command inside the container (its namespaces and root), with a login-like environment.
inside() { nsenter -t "$leader" -a -r -w env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8 "$@"; }
for _ in $(seq 300); do inside test -S /run/systemd/private && break; sleep 0.1; done  # systemctl's bus
state=$(inside systemctl is-system-running --wait || true)
echo "system: $state"
case "$state" in running | degraded) ;; *) cat "$work/boot.log"; fail "boot ended $state" ;; esac
[ "$state" = degraded ] && inside systemctl --failed --no-pager

step "socket activation: the socket listens, the service waits for a client"
[ "$(inside systemctl is-active envmapd.socket)" = active ] || fail "envmapd.socket is not active"
[ "$(inside systemctl is-active envmapd.service || true)" = inactive ] || fail "envmapd.service runs before any client"
inside useradd --create-home --groups envmapd kiosk
inside useradd --create-home other

step "a render as a member of group envmapd (the first connection starts the daemon)"
inside runuser -u kiosk -- envmapctl ping || fail "envmapctl ping as kiosk"
[ "$(inside systemctl is-active envmapd.service)" = active ] || fail "the service did not start on the connection"
inside runuser -u kiosk -- envmapctl render --width 320 --height 240 -o /home/kiosk/frame.png || fail "render"
[ -s "$root/home/kiosk/frame.png" ] || fail "no frame.png"
status=$(inside systemctl show -p StatusText --value envmapd.service)
echo "StatusText: $status"
[ -n "$status" ] || fail "no STATUS= text"
inside journalctl -u envmapd.service --no-pager -o cat | grep -q "renderer:" || fail "the journal does not name the renderer"
inside runuser -u kiosk -- python3 -c 'import envmapd_client as e; c = e.Client.connect_unix(); c.hello("system-test"); print("python:", c.ping(7))'

step "a non-member is refused"
set +e
inside runuser -u other -- envmapctl ping 2>"$work/other.err"
code=$?
set -e
cat "$work/other.err"
[ "$code" = 3 ] || fail "a user outside group envmapd got exit $code, not 3 (cannot connect)"
grep -q "Permission denied" "$work/other.err" || fail "the refusal does not say permission denied"

step "systemctl reload (SIGHUP)"
pid=$(inside systemctl show -p MainPID --value envmapd.service)
inside systemctl reload envmapd.service || fail "systemctl reload"
sleep 1
[ "$(inside systemctl show -p MainPID --value envmapd.service)" = "$pid" ] || fail "reload restarted the daemon"
inside journalctl -u envmapd.service --no-pager -o cat | grep -qi "reload" || fail "no reload in the journal"
inside runuser -u kiosk -- envmapctl ping || fail "ping after reload"

# Waits up to $2 s for envmapd.service to be active again under a main PID other than $1; sets $new.
restarted_after() {
  local old=$1 limit=$2 t0
  t0=$(date +%s)
  while [ "$(($(date +%s) - t0))" -lt "$limit" ]; do
    new=$(inside systemctl show -p MainPID --value envmapd.service)
    if [ "$new" != "$old" ] && [ "$new" != 0 ] && [ "$(inside systemctl is-active envmapd.service)" = active ]; then
      echo "restarted as $new after $(($(date +%s) - t0)) s"
      return 0
    fi
    sleep 0.5
  done
  return 1
}

step "the watchdog restarts a SIGSTOPped daemon"
pid=$(inside systemctl show -p MainPID --value envmapd.service)
watchdog_us=$(inside systemctl show -p WatchdogUSec --value envmapd.service)
echo "WatchdogUSec=$watchdog_us, stopping $pid"
inside sh -c "kill -STOP $pid"  # the shell's kill: procps is not installed
restarted_after "$pid" 40 || fail "not restarted within 40 s"
inside journalctl -u envmapd.service --no-pager -o cat | grep -qi "watchdog" || fail "the journal does not say watchdog"
inside runuser -u kiosk -- envmapctl ping || fail "ping after the watchdog restart"

step "Restart=on-failure after a crash (SIGSEGV)"
pid=$new
inside sh -c "kill -SEGV $pid"
restarted_after "$pid" 30 || fail "not restarted after the crash"
inside runuser -u kiosk -- envmapctl ping || fail "ping after the crash restart"

step "systemd-analyze verify and security on the installed units"
inside systemd-analyze verify /lib/systemd/system/envmapd.service /lib/systemd/system/envmapd.socket || fail "systemd-analyze verify"
# "→ Overall exposure level for envmapd.service: 1.1 OK"
score=$(inside systemd-analyze security --no-pager envmapd.service | sed -n 's/.*Overall exposure level for envmapd.service: \([0-9.]*\).*/\1/p')
echo "exposure: $score"
[[ "$score" =~ ^[0-9]+(\.[0-9]+)?$ ]] || fail "no exposure level in systemd-analyze security's output"
awk -v s="$score" 'BEGIN { exit !(s + 0 <= 2.0) }' || fail "exposure $score above 2.0"

step "remove keeps an edited configuration, purge deletes it"
echo "# edited by the system test" >>"$root/etc/envmapd/envmapd.toml"
inside env DEBIAN_FRONTEND=noninteractive apt-get remove -y -q envmapd >"$work/remove.log" 2>&1 || { cat "$work/remove.log"; fail "apt-get remove"; }
grep -q "edited by the system test" "$root/etc/envmapd/envmapd.toml" || fail "remove lost the edited configuration"
[ ! -e "$root/usr/bin/envmapd" ] || fail "remove left the daemon"
inside env DEBIAN_FRONTEND=noninteractive apt-get purge -y -q envmapd >"$work/purge.log" 2>&1 || { cat "$work/purge.log"; fail "apt-get purge"; }
[ ! -e "$root/etc/envmapd/envmapd.toml" ] || fail "purge left /etc/envmapd/envmapd.toml"

step "power off"
inside systemctl poweroff || true
wait "$booted" 2>/dev/null || true
trap - EXIT
echo "system test passed in $(($(date +%s) - start)) s"
