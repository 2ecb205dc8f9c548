#!/usr/bin/env python3
"""The skip policing of scripts/dev test, checked with a daemon that cannot start.

A broken build or a broken Mesa must fail CI, not leave it green with the daemon's suites skipped.
Here envmapd is replaced by a program that exits 1 at once, saying what a daemon without GL says,
and each way CI runs a suite is shown failing on it:

  * the Python client's suite and the hostile suite under ENVMAP_CI=1 (scripts/dev test sets it):
    pytest fails;
  * the same without ENVMAP_CI: pytest passes with its tests skipped, and scripts/check_skips.py
    fails on the --junitxml file pytest wrote;
  * a GoogleTest binary run directly, as the tsan-threads step runs them: its --gtest_output=xml
    skip fails check_skips.py unless tests/ci/allowed_skips.txt allows it (and passes when it does);
  * a report with no test case in it fails check_skips.py;
  * every pytest entry ctest has in this build tree writes its --junitxml file where scripts/dev
    collects them (a new pytest entry without one would escape the check).

usage: skip_policing_test.py <build dir> <pytest junit dir>; exit 0 when all hold.
"""

import json
import os
import pathlib
import stat
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
CHECK = [sys.executable, str(ROOT / "scripts" / "check_skips.py")]
ALLOWED = ROOT / "tests" / "ci" / "allowed_skips.txt"

# What envmapd prints when neither EGL nor OSMesa gives it a context, then its exit status for that.
FAKE_DAEMON = """#!/bin/sh
echo "envmapd: no GL context: egl-surfaceless: eglInitialize failed; osmesa: undefined symbol: OSMesaCreateContextAttribs" >&2
exit 1
"""

failures = []


def expect(cond, what, output=""):
    print(("ok:   " if cond else "FAIL: ") + what)
    if not cond:
        failures.append(what)
        if output:
            print("      " + output[-1500:].replace("\n", "\n      "))


def run(cmd, env=None, cwd=None):
    p = subprocess.run(cmd, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=240)
    return p.returncode, p.stdout


def clean_env(**extra):
    """The environment without the switches that change the policing (scripts/dev exports ENVMAP_CI=1
    when it runs this very test)."""
    env = {k: v for k, v in os.environ.items() if k not in ("ENVMAP_CI", "ENVMAP_ALLOW_SKIPS")}
    env.update(extra)
    return env


def pytest_suite(tmp, name, args, fake):
    """One pytest suite against the fake daemon, without and with ENVMAP_CI=1."""
    junit = os.path.join(tmp, f"{name}.xml")
    cmd = [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", f"--junitxml={junit}", *args]
    rc, out = run(cmd, clean_env(ENVMAPD_BINARY=fake))
    expect(rc == 0 and " skipped" in out, f"{name} without ENVMAP_CI: passes with its tests skipped (rc {rc})", out)
    rc_check, out_check = run([*CHECK, str(ALLOWED), junit], clean_env())
    expect(rc_check == 1 and "skipped and not allowed" in out_check,
           f"{name} without ENVMAP_CI: check_skips.py fails on its JUnit file (rc {rc_check})", out_check)
    print("      " + out_check.strip().replace("\n", "\n      ")[:600])
    rc_allow, _ = run([*CHECK, str(ALLOWED), junit], clean_env(ENVMAP_ALLOW_SKIPS="1"))
    expect(rc_allow == 0, f"{name}: ENVMAP_ALLOW_SKIPS=1 turns that into a warning (rc {rc_allow})")
    rc_ci, out_ci = run(cmd, clean_env(ENVMAPD_BINARY=fake, ENVMAP_CI="1"))
    expect(rc_ci not in (0, 5) and "ENVMAP_CI=1" in out_ci,
           f"{name} under ENVMAP_CI=1: pytest fails (rc {rc_ci})", out_ci)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    build, junit_dir = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    with tempfile.TemporaryDirectory(prefix="envmap-skip-policing-") as tmp:
        fake = os.path.join(tmp, "envmapd")
        with open(fake, "w") as f:
            f.write(FAKE_DAEMON)
        os.chmod(fake, stat.S_IRWXU)
        rc, out = run([fake, "--socket", os.path.join(tmp, "s")])
        expect(rc == 1, "the fake envmapd exits 1 at once")

        pytest_suite(tmp, "client_python", [str(ROOT / "client" / "python" / "tests" / "test_daemon.py")], fake)
        pytest_suite(tmp, "hostile", [str(ROOT / "tests" / "hostile" / "test_hostile.py"),
                                      "-k", "test_mesh_released_when_owner_closes"], fake)

        # A GoogleTest binary run directly: ListenFdsChild.Report skips outside systemd-socket-activate.
        gtest = build / "tests" / "listen_fds_test"
        expect(gtest.exists(), f"{gtest} is built")
        if gtest.exists():
            xml = os.path.join(tmp, "gtest.xml")
            rc, out = run([str(gtest), "--gtest_filter=ListenFdsChild.Report", f"--gtest_output=xml:{xml}"],
                          clean_env())
            expect(rc == 0, f"listen_fds_test runs its one test (rc {rc})", out)
            rc, out = run([*CHECK, str(ALLOWED), xml], clean_env())
            expect(rc == 0 and "1 skipped, 1 of them allowed" in out,
                   f"check_skips.py passes a GoogleTest skip that allowed_skips.txt allows (rc {rc})", out)
            none_allowed = os.path.join(tmp, "none_allowed.txt")
            with open(none_allowed, "w") as f:
                f.write("# nothing\n")
            rc, out = run([*CHECK, none_allowed, xml], clean_env())
            expect(rc == 1 and "skipped and not allowed: ListenFdsChild.Report" in out,
                   f"check_skips.py fails a GoogleTest skip that is not allowed (rc {rc})", out)

        empty = os.path.join(tmp, "empty.xml")
        with open(empty, "w") as f:
            f.write('<?xml version="1.0"?><testsuites name="AllTests"></testsuites>\n')
        rc, out = run([*CHECK, str(ALLOWED), empty], clean_env())
        expect(rc == 1 and "no test case" in out, f"check_skips.py fails a report with no test case (rc {rc})", out)

    # Every pytest entry of this tree reports to the check.
    rc, out = run(["ctest", "--test-dir", str(build), "--show-only=json-v1"])
    expect(rc == 0, "ctest lists this tree's tests", out)
    if rc == 0:
        pytests = [t for t in json.loads(out)["tests"] if "pytest" in t.get("command", [])]
        expect(len(pytests) >= 2, f"the pytest entries are found ({[t['name'] for t in pytests]})")
        for t in pytests:
            wanted = f"--junitxml={junit_dir}/{t['name']}.xml"
            expect(wanted in t["command"], f"{t['name']} writes {wanted}", " ".join(t["command"]))

    print(f"skip_policing: {len(failures)} failed" if failures else "skip_policing: all held")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
