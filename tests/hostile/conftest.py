"""Fixtures of the hostile-client suite: the envmapd binary, a daemon with its good client per test
class, and the figures table printed at the end of the run (one table per test)."""

import collections
import contextlib
import os
import pathlib
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import hostile  # noqa: E402

# (test node id, AttackResult) in the order they ran.
RESULTS = []

# scripts/dev test sets ENVMAP_CI=1: there a daemon without GL is a broken Mesa and fails every test
# here; elsewhere such a daemon skips them. (ctest runs this suite with --junitxml, and
# scripts/check_skips.py fails on any skip it finds there that tests/ci/allowed_skips.txt does not allow.)
CI = os.environ.get("ENVMAP_CI") == "1"


def missing(reason):
    """Something the suite needs is not here: a failure in CI, a skip elsewhere."""
    if CI:
        pytest.fail(f"{reason} (ENVMAP_CI=1: nothing may be missing)", pytrace=False)
    pytest.skip(reason)


@pytest.fixture(scope="session")
def binary():
    b = hostile.binary_path()
    if not b:
        missing("ENVMAPD_BINARY is not set to an executable (ctest sets it)")
    return b


class Env:
    """A started daemon (warmed up; its start-up RSS measured) and the good client watching it."""

    def __init__(self, daemon, good):
        self.daemon = daemon
        self.good = good


@contextlib.contextmanager
def daemon_env(binary, flags=None, name="envmapd", good=True):
    d = hostile.Daemon(binary, flags, name)
    try:
        d.start()
    except hostile.StartError as e:
        d.close()
        if e.no_gl:
            missing(f"envmapd has no GL here: {e}")
        pytest.fail(f"envmapd did not start with {d.args[1:]}: {e}", pytrace=False)
    g = None
    try:
        d.warm_up()
        if good:
            g = hostile.GoodClient(d.sock)
        yield Env(d, g)
    finally:
        if g is not None:
            g.stop()
        d.close()


@pytest.fixture
def record(request):
    """record(result) keeps an AttackResult for the summary table of this test."""
    def _record(result):
        RESULTS.append((request.node.nodeid, result))
        return result
    return _record


def pytest_terminal_summary(terminalreporter):
    if not RESULTS:
        return
    tr = terminalreporter
    tr.write_sep("=", "hostile clients: the good client's ping latency, daemon RSS and fds per attack")
    tr.write_line(f"bounds: ping max <= {hostile.PING_LIMIT_S * 1000:.0f} ms; peak RSS <= budget + start-up RSS + "
                  f"{hostile.PEAK_MARGIN // hostile.MiB} MiB; after: fds back to before, RSS <= start-up + "
                  f"{hostile.AFTER_MARGIN // hostile.MiB} MiB")
    by_test = collections.OrderedDict()
    for nodeid, r in RESULTS:
        by_test.setdefault(nodeid, []).append(r)
    for nodeid, results in by_test.items():
        tr.write_line("")
        tr.write_line(nodeid.split("::", 1)[-1] + f"  (budget {results[0].budget // hostile.MiB} MiB, start-up RSS "
                      f"{results[0].startup_rss / hostile.MiB:.0f} MiB)")
        tr.write_line(hostile.markdown_table(hostile.TABLE_HEAD, [r.row() for r in results]))
        for r in results:
            for p in r.problems + r.notes.get("_fail", []):
                tr.write_line(f"  ! {r.name}: {p}")
    path = os.environ.get("ENVMAP_HOSTILE_REPORT")
    if path:
        with open(path, "w") as f:
            for nodeid, results in by_test.items():
                f.write(f"### {nodeid}\n\n" + hostile.markdown_table(hostile.TABLE_HEAD, [r.row() for r in results]) +
                        "\n\n")
