"""Fairness within one uid: connections of a uid that never say hello cannot lock out a client of the
same uid that does. At max-connections-per-peer the oldest silent connection is closed with a busy
error to make room; only connections that said hello count against a newcomer."""

import time

from conftest import daemon_env
import hostile

# A long hello timeout: without the rule, the silent connections would hold their slots this long.
FLAGS = {"--hello-timeout-ms": "5000", "--max-connections-per-peer": "16", "--max-clients": "64"}


def test_silent_connections_of_a_uid_do_not_lock_out_its_hello(binary):
    with daemon_env(binary, FLAGS, good=False) as env:
        d = env.daemon
        silent = []
        try:
            for _ in range(300):
                silent.append(hostile.Conn(d.sock, 5))
            t0 = time.monotonic()
            good = hostile.connect(d.sock, "fair", timeout=5)  # the same uid: hello answered, not busy
            admitted_s = time.monotonic() - t0
            try:
                assert good.ping(28) == 28
            finally:
                good.close()
            print(f"\n[ figures ] a hello after 300 silent connections of its uid: served in "
                  f"{admitted_s * 1000:.1f} ms")
            res = hostile.wait_all_closed(silent[:-16], 3.0)
        finally:
            for c in silent:
                c.close()
        busy = 0
        for _, (frames, how, _) in res.items():
            errs = [f for f in frames if f.is_error and f.request_id == 0]
            assert errs, f"a silent connection closed ({how}) without an error frame"
            if errs[0].code == hostile.code("busy"):
                busy += 1
        assert busy == len(res), f"only {busy} of {len(res)} evicted silent connections were told busy"


def test_connections_that_said_hello_still_count_against_the_limit(binary):
    with daemon_env(binary, FLAGS, good=False) as env:
        d = env.daemon
        held = []
        try:
            for i in range(16):
                held.append(hostile.connect(d.sock, f"held-{i}", timeout=5))
            extra = hostile.Conn(d.sock, 5)
            frames, how, _ = extra.read_until_close(5.0)
            extra.close()
            errs = [f for f in frames if f.is_error and f.request_id == 0]
            assert errs and errs[0].code == hostile.code("busy"), (frames, how)
            assert all(c.ping(i) == i for i, c in enumerate(held)), "the connections that said hello are served"
        finally:
            for c in held:
                c.close()
