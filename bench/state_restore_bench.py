#!/usr/bin/env python3
"""envmapd's start-up with and without a saved state (Python 3.11 standard library only).

    bench/state_restore_bench.py [--envmapd PATH] [--reps 5]

Starts the daemon --reps times on an empty state directory (the baseline: the configured default
scene only) and --reps times on a state directory holding a saved scene (the default UV sphere in
the built-in room, selected by a client), and reports the median time from spawn until the socket
answers hello (the socket opens just before READY=1), the median restore time the daemon logs, the
ratio of the two start-ups, and the state file's size. One daemon at a time; every loop is bounded.
"""
import argparse
import os
import pathlib
import re
import shutil
import statistics
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "hostile"))

import hostile  # noqa: E402


def start_once(binary: str, state_dir: str) -> tuple:
    d = hostile.Daemon(binary, {"--state-dir": state_dir})
    t0 = time.monotonic()
    d.start(timeout=120)
    up = time.monotonic() - t0
    with open(d.log_path, errors="replace") as f:
        m = re.search(r"state: restored.* in ([0-9.]+) ms", f.read())
    return d, up, (float(m.group(1)) if m else None)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--envmapd", default=os.environ.get("ENVMAPD_BINARY", "build/daemon/server/envmapd"))
    ap.add_argument("--reps", type=int, default=5)
    args = ap.parse_args()
    base, restored, restore_ms = [], [], []
    with tempfile.TemporaryDirectory(prefix="envmapd-state-bench-") as root:
        saved = os.path.join(root, "saved")
        d, _, _ = start_once(args.envmapd, saved)
        with hostile.connect(d.sock, "bench", 30) as c:
            m = c.call(hostile.select_default_sphere, 60)
            assert not m.is_error, m
        d.close()  # SIGTERM: the pending write is flushed
        size = os.stat(os.path.join(saved, "scene.state")).st_size
        for _ in range(args.reps):
            empty = tempfile.mkdtemp(dir=root)
            d, up, _ = start_once(args.envmapd, empty)
            d.close()
            base.append(up)
            d, up, ms = start_once(args.envmapd, saved)
            d.close()
            restored.append(up)
            restore_ms.append(ms)
            shutil.rmtree(empty)
    mb, mr = statistics.median(base), statistics.median(restored)
    print("| start-up | median (s) |")
    print("|---|---|")
    print(f"| configured default scene, no saved state | {mb:.3f} |")
    print(f"| saved default scene restored | {mr:.3f} (ratio {mr / mb:.2f}) |")
    print(f"\nrestore (logged by the daemon): median {statistics.median(restore_ms):.1f} ms over {args.reps}; "
          f"state file {size} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
