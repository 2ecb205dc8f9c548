"""Shared fixtures: the module under test on sys.path, SPEC.md's examples, and a running envmapd."""

import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time

import pytest

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import envmapd_client  # noqa: E402

SPEC = pathlib.Path(os.environ.get("ENVMAP_PROTOCOL_SPEC", HERE.parents[2] / "protocol" / "SPEC.md"))

# scripts/dev test sets ENVMAP_CI=1: there a daemon that cannot start is a broken build or a broken
# Mesa, and must fail; on a developer's machine without GL it is a skip. (The skips that remain are
# policed too: ctest runs this suite with --junitxml, which scripts/check_skips.py reads.)
CI = os.environ.get("ENVMAP_CI") == "1"


def missing(reason):
    """Something the test needs is not here: a failure in CI, a skip elsewhere."""
    if CI:
        pytest.fail(f"{reason} (ENVMAP_CI=1: nothing may be missing)", pytrace=False)
    pytest.skip(reason)


def spec_examples():
    """{name: bytes} for each '<!-- example: name -->' block of SPEC.md §9."""
    text = SPEC.read_text(encoding="utf-8")
    out = {}
    for m in re.finditer(r"<!-- example: (\w+) -->\s*```text\n(.*?)```", text, re.S):
        data = bytearray()
        for line in m.group(2).splitlines():
            hexpart = line.split("#", 1)[0].split()[1:]  # drop the offset column
            data += bytes(int(tok, 16) for tok in hexpart)
        out[m.group(1)] = bytes(data)
    return out


@pytest.fixture(scope="session")
def examples():
    if not SPEC.exists():
        pytest.skip(f"no {SPEC}")
    return spec_examples()


@pytest.fixture(scope="module")
def daemon():
    """envmapd on a temporary socket with software GL; without the binary or GL: missing()."""
    binary = os.environ.get("ENVMAPD_BINARY")
    if not binary or not os.access(binary, os.X_OK):
        missing("ENVMAPD_BINARY is not set to an executable (ctest sets it)")
    tmp = tempfile.TemporaryDirectory(prefix="envmapd-py-")
    sock = os.path.join(tmp.name, "envmapd.sock")
    log = open(os.path.join(tmp.name, "envmapd.log"), "w+")
    proc = subprocess.Popen([binary, "--socket", sock, "--backend", "egl-surfaceless", "--face-size", "64",
                             "--sphere-triangles", "800"], stderr=log)
    deadline = time.monotonic() + 30
    while True:
        try:
            envmapd_client.Client.connect_unix(sock, timeout=5).close()
            break
        except OSError:
            if proc.poll() is not None or time.monotonic() > deadline:
                proc.kill()
                log.seek(0)
                missing(f"envmapd did not start (exit status {proc.wait()}; no GL?): " + log.read()[-500:])
            time.sleep(0.02)
    yield sock
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
    log.close()
    tmp.cleanup()
