#!/usr/bin/env bash
# Runs cross-built GoogleTest suites under an emulator, JOBS at a time, one log per suite, and prints
# one line per suite (tests passed, skipped, failed, seconds) and the total; exit 1 when any suite
# failed, crashed, timed out or ran no test. Called by scripts/cross_test.sh inside its root, from
# the test build directory (the executables are in tests/).
#
#   cross_run_suites.sh EMULATOR JOBS SUITE...
set -uo pipefail
emulator=$1 jobs=$2
shift 2
logs=cross-logs
rm -rf "$logs" && mkdir -p "$logs"
# Tests that user-mode emulation cannot run without binfmt_misc, and why; with qemu registered there
# (/proc/sys/fs/binfmt_misc/qemu-aarch64) they run like the rest.
# exclude_SUITE holds the gtest filter of what SUITE leaves out.
if [ ! -e /proc/sys/fs/binfmt_misc/qemu-aarch64 ]; then
  # systemd-socket-activate, a program of the build machine, execs the arm64 test binary itself.
  export exclude_listen_fds_test=ListenFds.ThroughSystemdSocketActivate
  echo "excluded without binfmt_misc: $exclude_listen_fds_test"
fi
# Per suite; the slowest (uv_refinement_test, the 10^5-triangle stress samples) take about a minute
# under qemu, far from the half hour of the timeout.
run_one() {
  local name=$1 t0 rc excluded="exclude_$1"
  local filter=()
  [ -n "${!excluded:-}" ] && filter=("--gtest_filter=-${!excluded}")
  t0=$(date +%s)
  timeout 1800 "$emulator" "tests/$name" --gtest_color=no "${filter[@]}" >"$logs/$name.log" 2>&1
  rc=$?
  echo "$rc $(($(date +%s) - t0))" >"$logs/$name.rc"
}
export -f run_one
export emulator logs
printf '%s\n' "$@" | xargs -P "$jobs" -I{} bash -c 'run_one {}'

failed=0 total_pass=0 total_skip=0
for name in "$@"; do
  read -r rc secs <"$logs/$name.rc"
  # gtest's summary: "[  PASSED  ] 12 tests." / "[  SKIPPED ] 1 test, listed below:" / "[  FAILED  ] 2 tests, ..."
  pass=$(sed -n 's/^\[  PASSED  \] \([0-9]*\) tests\{0,1\}\..*/\1/p' "$logs/$name.log")
  skip=$(sed -n 's/^\[  SKIPPED \] \([0-9]*\) tests\{0,1\},.*/\1/p' "$logs/$name.log")
  fails=$(sed -n 's/^\[  FAILED  \] \([0-9]*\) tests\{0,1\},.*/\1/p' "$logs/$name.log")
  pass=${pass:-0} skip=${skip:-0} fails=${fails:-0}
  status=ok
  if [ "$rc" != 0 ] || [ "$fails" != 0 ] || [ "$((pass + skip))" = 0 ]; then
    status="FAILED (exit $rc)"
    failed=$((failed + 1))
  fi
  total_pass=$((total_pass + pass)) total_skip=$((total_skip + skip))
  printf '%-32s %4s passed %3s skipped %3s failed %5s s  %s\n' "$name" "$pass" "$skip" "$fails" "$secs" "$status"
  if [ "$status" != ok ]; then
    grep -E '^\[  FAILED  \]|Failure|error' "$logs/$name.log" | head -20 | sed 's/^/    /'
  fi
  # Skips are worth seeing: they say what the emulated machine lacks.
  grep -A1 -E '^\[  SKIPPED \] [A-Za-z]' "$logs/$name.log" | grep -v '^--$' | head -6 | sed 's/^/    /' || true
done
echo "suites: $# run, $failed failed; tests: $total_pass passed, $total_skip skipped"
[ "$failed" = 0 ]
