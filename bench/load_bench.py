#!/usr/bin/env python3
"""envmapd under load and under attack, from the outside (Python 3.11 standard library only).

    bench/load_bench.py [--envmapd PATH] [--reps 3] [--seconds 5] [--csv out/bench/load.csv]
    bench/load_bench.py soak [--minutes 10] [--envmapd PATH]

Default mode (`scripts/dev loadbench`):
  1. the good client's ping latency (a process under uid 65534 when run as root, one ping every
     10 ms) while each hostile attack of tests/hostile/hostile.py runs (goal: p99 <= 50 ms);
  2. the same latency with 0, 1 and 4 clients rendering 1920x1080 atlas-proj continuously (raw
     RGBA8, memfd delivery: each client maps the sealed memfd and touches every page), and the frames
     per second served to 1 and 4 clients.
  Medians over --reps repetitions; markdown tables on stdout (for bench/README.md), every repetition
  and the medians in the CSV.

throughput (`scripts/dev throughput`): frames per second served to 1 and 4 clients rendering
  atlas-proj back to back (raw RGBA8 by memfd, every page touched, a moving eye so that every frame
  makes its UV buffer), at 512² and 1920x1080, with the default sphere at 10^5 and 10^6 triangles;
  beside it the GL-only bound of the same frames: 1 / (render_ns + readback_ns), the daemon's own
  draw (with the UV upload) and readback, which the pipelined frame path (the next render's UV
  buffer made while the current frame draws) approaches; and the same run's serial daemon
  (--render-pipeline-depth 1) as the baseline. Medians over --reps.

soak (`scripts/dev soak [MINUTES]`): good clients (the pinger, and a renderer at ~10 frames/s of
640x480) and hostile ones (the attacks, in turn, each bounded) against one daemon for N minutes.
Every minute: daemon RSS, Shmem and fd count (and once at the start). At the end: the least-squares slope of RSS and of the fd count per
minute, the good clients' latency percentiles, and how each attack ended. Exit 1 when RSS grows by
more than 2 MiB/min, the fd count by more than 0.5/min, a good client saw an error or a ping waited
more than 1 s, an attack broke one of its bounds, or the daemon did not exit 0 on SIGTERM.
Unix socket only; every loop is bounded; it stops by itself.
"""

from __future__ import annotations

import argparse
import collections
import csv
import math
import mmap
import os
import pathlib
import statistics
import sys
import threading
import time
import traceback

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(REPO / "tests" / "hostile"))

import hostile as h  # noqa: E402
from hostile import MiB, ec  # noqa: E402

GOAL_P99_MS = 50.0

# (name, attack): idle, then the attacks of tests/hostile (each a bounded run of legal requests).
ATTACKS = [("none (idle)", lambda d: time.sleep(3.0))] + h.STANDARD_ATTACKS

# The soak's hostile mix: smaller, so that a round takes seconds and the daemon sees many rounds.
SOAK_ATTACKS = [
    ("no hello ×16", lambda d: h.attack_no_hello(d, 16)),
    ("100 connections", lambda d: h.attack_flood(d, 100)),
    ("upload_mesh 32 MiB", lambda d: h.attack_big_upload(d, 32 * MiB)),
    ("upload cut mid-body", lambda d: h.attack_disconnect_mid_upload(d, 16 * MiB, 2)),
    ("memfd 1024², never read", lambda d: h.attack_memfd_never_read(d, 1024, 8, solo=False)),
    ("64 MiB body, ping", lambda d: h.attack_announced_body(d, h.T_PING, h.code("limit_exceeded"), 64 * MiB)),
    ("64 MiB body, unknown", lambda d: h.attack_announced_body(d, h.T_UNKNOWN, h.code("unknown_message_type"),
                                                                64 * MiB)),
    ("get_uvs ×50", lambda d: h.attack_uvs_flood(d, 50, 256)),
    ("slowloris ×4", lambda d: h.attack_slowloris(d, 4, 0.1)),
    ("6 PNG faces → 1024²", lambda d: h.attack_png_faces(d, 1024)),
    ("raytrace 1024²", lambda d: h.attack_raytrace(d, 1024)),
    ("PNG 1024², never read", lambda d: h.attack_png_never_read(d, 1024, 6)),
]


# ---- rendering clients --------------------------------------------------------------------------------


class Renderer(threading.Thread):
    """One connection rendering back to back (raw RGBA8 by memfd; every page of the mapping touched),
    until stop; counts frames and keeps each round trip. With outstanding=2 it keeps one render
    pending behind the one in flight (sent when the reply before it arrives), as a client that
    pipelines its poses does."""

    def __init__(self, sock: str, width: int, height: int, pace_s: float = 0.0, name: str = "renderer",
                 eye_offset: float = 0.0, outstanding: int = 1):
        super().__init__(daemon=True, name=name)
        self.sock, self.width, self.height, self.pace_s = sock, width, height, pace_s
        self.eye_offset = eye_offset  # clients of their own eyes share no UV buffer
        self.outstanding = outstanding
        self.stop_event = threading.Event()
        self.frames = 0
        self.errors = collections.Counter()
        self.rtts_ms: list = []
        self.first_frame_t = None
        self.last_frame_t = None
        self.gl_ms: list = []  # per frame: the daemon's render_ns + readback_ns (the GL work)
        self.uv_ms: list = []  # per frame: its uv_ns

    def _send(self, conn, i):
        # A moving viewer: a new eye every frame for longer than any run, so no UV buffer is served
        # from the daemon's cache (it keeps the last 8).
        eye = (0.6 + 1e-6 * (i % 100000) + self.eye_offset, 1.2, 3.2)
        rid = conn.rid()
        conn.send(h.render_frame(self.width, self.height, mode=ec.RenderMode.ATLAS_PROJ, fmt=0,
                                 delivery=ec.Delivery.MEMFD, eye=eye)(rid))
        return rid, time.monotonic()

    def _take(self, conn, m, t0) -> None:
        if m.is_error:
            self.errors[h.code_name(m.code)] += 1
            return
        frame = ec.decode_frame(m.body, m.flags, version=conn.version)
        self.gl_ms.append((frame.render_ns + frame.readback_ns) / 1e6)
        self.uv_ms.append(frame.uv_ns / 1e6)
        if m.fd is not None:
            size = self.width * self.height * 4
            with mmap.mmap(m.fd, size, flags=mmap.MAP_SHARED, prot=mmap.PROT_READ) as mm:
                _ = mm[::4096]
            m.close_fd()
        t1 = time.monotonic()
        self.frames += 1
        self.rtts_ms.append((t1 - t0) * 1000)
        if self.first_frame_t is None:
            self.first_frame_t = t1
        self.last_frame_t = t1

    def run(self) -> None:
        conn = None
        i = 0
        in_flight = collections.deque()
        while not self.stop_event.is_set():
            try:
                if conn is None:
                    conn = h.connect(self.sock, self.name, 30)
                    in_flight.clear()
                while len(in_flight) < self.outstanding:
                    i += 1
                    in_flight.append(self._send(conn, i))
                rid, t0 = in_flight.popleft()
                self._take(conn, conn.wait(rid, 30), t0)
                if self.pace_s:
                    self.stop_event.wait(max(0.0, self.pace_s - (time.monotonic() - t0)))
            except (h.Closed, TimeoutError, OSError, ec.EnvmapdError) as e:
                self.errors[type(e).__name__] += 1
                if conn is not None:
                    conn.close()
                conn = None
                self.stop_event.wait(0.1)
        if conn is not None:
            conn.close()

    def stop(self) -> None:
        self.stop_event.set()
        self.join(60)


# ---- the benchmark ------------------------------------------------------------------------------------------


def median(values):
    values = [v for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return statistics.median(values) if values else math.nan


def fmt(v, digits=1):
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


def start_env(args):
    d = h.Daemon(args.envmapd, dict(h.DEFAULTS), "loadbench").start()
    d.warm_up()
    if d.dropped:
        print(f"note: {args.envmapd} does not know {d.dropped}: started without them", file=sys.stderr)
    good = h.GoodClient(d.sock)
    return d, good


def bench(args) -> int:
    d, good = start_env(args)
    rows = []   # CSV rows
    try:
        # 1. ping latency during each attack
        per_attack = collections.OrderedDict()
        for rep in range(args.reps):
            for name, fn in ATTACKS:
                if args.only and not any(s in name for s in args.only):
                    continue
                print(f"[rep {rep + 1}/{args.reps}] {name}", file=sys.stderr, flush=True)
                try:
                    r = h.measure(d, good, name, lambda: fn(d) or {})
                except Exception as e:  # noqa: BLE001 - a broken attack is a result, not the end of the run
                    print(f"  failed: {e}", file=sys.stderr)
                    traceback.print_exc()
                    continue
                problems = r.problems + r.notes.get("_fail", [])
                per_attack.setdefault(name, []).append(r)
                rows.append({"kind": "attack", "name": name, "clients": "", "rep": rep + 1,
                             "p50_ms": fmt(r.ping["p50"], 2), "p99_ms": fmt(r.ping["p99"], 2),
                             "max_ms": fmt(r.ping["max"], 2), "pings": r.ping["n"], "fps": "", "fps_per_client": "",
                             "rss_before_mib": f"{r.before.rss / MiB:.1f}", "rss_peak_mib": f"{r.peak_rss / MiB:.1f}",
                             "rss_after_mib": f"{r.after.rss / MiB:.1f}", "fds_before": r.before.fds,
                             "fds_after": r.after.fds, "problems": " | ".join(problems)})
                if not d.alive():
                    print("the daemon died; stopping", file=sys.stderr)
                    return 1

        # 2. 0, 1, 4 clients rendering 1080p atlas-proj
        render_results = collections.OrderedDict()
        for rep in range(args.reps):
            for n in (0, 1, 4):
                print(f"[rep {rep + 1}/{args.reps}] {n} clients rendering 1920x1080", file=sys.stderr, flush=True)
                rs = [Renderer(d.sock, 1920, 1080, name=f"r{i}") for i in range(n)]
                for r in rs:
                    r.start()
                time.sleep(1.0)   # past each renderer's first frame
                frames0 = [r.frames for r in rs]
                good.wait_past(time.monotonic())
                a = time.monotonic()
                time.sleep(args.seconds)
                b = time.monotonic()
                frames1 = [r.frames for r in rs]
                good.wait_past(b)
                for r in rs:
                    r.stop()
                w = good.window(a, b)
                fps = sum(f1 - f0 for f0, f1 in zip(frames0, frames1)) / (b - a)
                errs = sum((r.errors for r in rs), collections.Counter())
                render_results.setdefault(n, []).append((w, fps, errs))
                rows.append({"kind": "render", "name": "atlas-proj 1920x1080 raw memfd", "clients": n, "rep": rep + 1,
                             "p50_ms": fmt(w["p50"], 2), "p99_ms": fmt(w["p99"], 2), "max_ms": fmt(w["max"], 2),
                             "pings": w["n"], "fps": fmt(fps, 2) if n else "",
                             "fps_per_client": fmt(fps / n, 2) if n else "", "rss_before_mib": "", "rss_peak_mib": "",
                             "rss_after_mib": "", "fds_before": "", "fds_after": "",
                             "problems": " | ".join(f"{k}×{v}" for k, v in errs.items())})
    finally:
        good.stop()
        d.close()

    # medians
    print(f"\nenvmapd load benchmark: {os.cpu_count()} cores, {args.reps} repetitions (medians), binary "
          f"{args.envmapd}; good client: ping every 10 ms from uid {good.uid}; goal p99 <= {GOAL_P99_MS:.0f} ms\n")
    head = ["attack", "ping p50 ms", "ping p99 ms", "ping max ms", "p99 goal", "peak RSS MiB", "bounds"]
    table = []
    for name, results in per_attack.items():
        p50 = median([r.ping["p50"] for r in results])
        p99 = median([r.ping["p99"] for r in results])
        mx = median([r.ping["max"] for r in results])
        peak = median([r.peak_rss / MiB for r in results])
        bad = sum(1 for r in results if r.problems or r.notes.get("_fail"))
        table.append([name, fmt(p50), fmt(p99), fmt(mx), "met" if p99 <= GOAL_P99_MS else "**missed**", fmt(peak, 0),
                      "held" if not bad else f"broken in {bad}/{len(results)}"])
        rows.append({"kind": "attack", "name": name, "rep": "median", "p50_ms": fmt(p50, 2), "p99_ms": fmt(p99, 2),
                     "max_ms": fmt(mx, 2), "rss_peak_mib": fmt(peak, 1)})
    print(h.markdown_table(head, table))
    print()
    head = ["clients rendering 1080p atlas-proj (raw, memfd)", "ping p50 ms", "ping p99 ms", "p99 goal",
            "frames/s served", "frames/s per client"]
    table = []
    for n, results in render_results.items():
        p50 = median([w["p50"] for w, _, _ in results])
        p99 = median([w["p99"] for w, _, _ in results])
        fps = median([f for _, f, _ in results]) if n else math.nan
        table.append([str(n), fmt(p50), fmt(p99), "met" if p99 <= GOAL_P99_MS else "**missed**", fmt(fps),
                      fmt(fps / n) if n else "n/a"])
        rows.append({"kind": "render", "name": "atlas-proj 1920x1080 raw memfd", "clients": n, "rep": "median",
                     "p50_ms": fmt(p50, 2), "p99_ms": fmt(p99, 2), "fps": fmt(fps, 2) if n else "",
                     "fps_per_client": fmt(fps / n, 2) if n else ""})
    print(h.markdown_table(head, table))

    out = pathlib.Path(args.csv)
    out.parent.mkdir(parents=True, exist_ok=True)
    fields = ["kind", "name", "clients", "rep", "p50_ms", "p99_ms", "max_ms", "pings", "fps", "fps_per_client",
              "rss_before_mib", "rss_peak_mib", "rss_after_mib", "fds_before", "fds_after", "problems"]
    with out.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, restval="")
        w.writeheader()
        w.writerows(rows)
    print(f"\nwrote {out}", file=sys.stderr)
    return 0


# ---- soak -------------------------------------------------------------------------------------------------------


def measure_served(d, width, height, n, seconds, outstanding=1):
    """Frames/s served to n clients of daemon d, and the medians of their frames' GL and UV ms."""
    clients = [Renderer(d.sock, width, height, name=f"tp{i}", eye_offset=1e-3 * i, outstanding=outstanding)
               for i in range(n)]
    for c in clients:
        c.start()
    time.sleep(1.0)  # past the first frames (buffers sized, caches warm)
    frames0, gl0 = [c.frames for c in clients], [len(c.gl_ms) for c in clients]
    a = time.monotonic()
    time.sleep(seconds)
    b = time.monotonic()
    frames1 = [c.frames for c in clients]
    gl = [ms for c, i in zip(clients, gl0) for ms in c.gl_ms[i:]]
    uv = [ms for c, i in zip(clients, gl0) for ms in c.uv_ms[i:]]
    for c in clients:
        c.stop()
    errors = sum((c.errors for c in clients), collections.Counter())
    fps = sum(f1 - f0 for f0, f1 in zip(frames0, frames1)) / (b - a)
    return fps, (median(gl) if gl else math.nan), (median(uv) if uv else math.nan), errors


def throughput(args) -> int:
    """Each configuration against two daemons started side by side, loaded in turn within each
    repetition: the pipelined frame path (--render-pipeline-depth 2, the default) and the serial one
    (1) as the same run's baseline, beside the GL-only bound of the pipelined daemon's frames. The
    row of one client keeping a render pending takes its serial baseline from the one-client row."""
    rows, table = [], []
    for triangles in args.triangles:
        flags = dict(h.DEFAULTS)
        flags.update({"--sphere-triangles": str(triangles), "--memory-budget": "2G", "--max-memfd-frames": "4"})
        if args.readback:
            flags["--readback"] = args.readback
        daemons = {}
        try:
            for depth in (2, 1):
                f = dict(flags)
                f["--render-pipeline-depth"] = str(depth)
                daemons[depth] = h.Daemon(args.envmapd, f, f"throughput{depth}").start()
                daemons[depth].warm_up()
            for width, height in ((512, 512), (1920, 1080)):
                # 1 and 4 clients waiting for each frame before asking for the next, and 1 client
                # that keeps one render pending ("1 (2 sent)").
                serial_one = None  # the serial daemon's frames/s for one client waiting for each frame
                for n, outstanding in ((1, 1), (1, 2), (4, 1)):
                    results = {1: [], 2: []}
                    # A client keeping one render pending is compared with the serial daemon serving
                    # one client as well as it can: against depth 1 it would have each pending render
                    # superseded by the next it sends (the daemon's stale-drop), a storm of
                    # `superseded` replies rather than a baseline.
                    depths = (2, 1) if outstanding == 1 else (2,)
                    for rep in range(args.reps):
                        for depth in depths:
                            print(f"[rep {rep + 1}/{args.reps}] {triangles} tris {width}x{height}, {n} client(s) "
                                  f"with {outstanding} sent, pipeline depth {depth}", file=sys.stderr, flush=True)
                            fps, gl, uv, errors = measure_served(daemons[depth], width, height, n, args.seconds,
                                                                 outstanding)
                            bound = 1000.0 / gl if gl == gl else math.nan
                            results[depth].append((fps, bound, gl, uv))
                            rows.append({"triangles": triangles, "size": f"{width}x{height}", "clients": n,
                                         "outstanding": outstanding, "pipeline_depth": depth, "rep": rep, "fps": fmt(fps, 2),
                                         "gl_bound_fps": fmt(bound, 2), "gl_ms": fmt(gl, 2), "uv_ms": fmt(uv, 2),
                                         "errors": dict(errors)})
                            if errors:
                                print(f"  errors: {dict(errors)}", file=sys.stderr)
                    fps = median([r[0] for r in results[2]])
                    serial = median([r[0] for r in results[1]]) if results[1] else serial_one
                    if n == 1 and outstanding == 1:
                        serial_one = serial
                    bound = median([r[1] for r in results[2]])
                    clients = str(n) if outstanding == 1 else f"{n} ({outstanding} sent)"
                    table.append([f"{triangles:,}".replace(",", " "), f"{width}x{height}", clients, fmt(fps),
                                  fmt(serial), fmt(fps / serial, 2), fmt(bound), fmt(fps / bound, 2),
                                  fmt(median([r[2] for r in results[2]]), 2), fmt(median([r[3] for r in results[2]]), 2)])
        finally:
            for d in daemons.values():
                d.close()
    print("| triangles | size | clients | frames/s served | serial (depth 1) | pipelined / serial | GL-only bound "
          "| served / bound | GL ms per frame | UV ms per frame |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in table:
        print("| " + " | ".join(r) + " |")
    os.makedirs(os.path.dirname(args.csv) or ".", exist_ok=True)
    path = args.csv.replace("load.csv", "throughput.csv") if args.csv.endswith("load.csv") else args.csv
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["triangles", "size", "clients", "outstanding", "pipeline_depth", "rep", "fps",
                                          "gl_bound_fps", "gl_ms", "uv_ms", "errors"])
        w.writeheader()
        w.writerows(rows)
    print(f"CSV: {path}", file=sys.stderr)
    return 0


def least_squares_slope(xs, ys):
    n = len(xs)
    if n < 2:
        return math.nan
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx else math.nan


def soak(args) -> int:
    d, good = start_env(args)
    renderer = Renderer(d.sock, 640, 480, pace_s=0.1, name="good-renderer")
    renderer.start()
    t_start = time.monotonic()
    deadline = t_start + args.minutes * 60
    minutes = []   # (minute, rss MiB, fds, shmem MiB)
    outcomes = collections.defaultdict(collections.Counter)
    stop = threading.Event()
    print(f"soak: {args.minutes} min against {args.envmapd} (pid {d.pid}); start-up RSS "
          f"{d.startup.rss / MiB:.1f} MiB, fds {d.startup.fds}", flush=True)
    print("| minute | RSS MiB | RssShmem MiB | fds | system Shmem MiB | attacks run |\n|---:|---:|---:|---:|---:|---:|",
          flush=True)
    runs = [0]

    def hostile_loop():
        i = 0
        while not stop.is_set() and time.monotonic() < deadline - 5:
            name, fn = SOAK_ATTACKS[i % len(SOAK_ATTACKS)]
            i += 1
            try:
                notes = fn(d) or {}
                outcomes[name]["broken" if notes.get("_fail") else "held"] += 1
            except Exception as e:  # noqa: BLE001 - counted, the soak goes on
                outcomes[name][f"raised {type(e).__name__}"] += 1
            runs[0] += 1
            if not d.alive():
                return

    s0 = d.snapshot()
    minutes.append((0, s0.rss / MiB, s0.fds, s0.shmem / MiB))
    print(f"| 0 | {s0.rss / MiB:.1f} | {s0.rss_shmem / MiB:.1f} | {s0.fds} | {s0.shmem / MiB:.0f} | 0 |", flush=True)
    t = threading.Thread(target=hostile_loop, daemon=True, name="hostile")
    t.start()
    minute = 0
    try:
        while time.monotonic() < deadline and d.alive():
            minute += 1
            target = t_start + 60 * minute
            while time.monotonic() < min(target, deadline) and d.alive():
                time.sleep(0.5)
            s = d.snapshot()
            minutes.append((minute, s.rss / MiB, s.fds, s.shmem / MiB))
            print(f"| {minute} | {s.rss / MiB:.1f} | {s.rss_shmem / MiB:.1f} | {s.fds} | {s.shmem / MiB:.0f} | "
                  f"{runs[0]} |", flush=True)
    finally:
        stop.set()
        t.join(120)
        renderer.stop()
        w = good.window(t_start, time.monotonic())
        alive = d.alive()
        good.stop()
        rc, secs = d.terminate()
        d.close()
    # Minute 0 is before any load: the first minute of load allocates what every code path keeps (the
    # UV cache, llvmpipe's buffers at each size, malloc's arenas), a step and not a leak. The slopes
    # are from minute 1 on when there are at least three samples from there.
    steady = [m for m in minutes if m[0] >= 1] if len(minutes) >= 4 else minutes
    xs = [m[0] for m in steady]
    rss_slope = least_squares_slope(xs, [m[1] for m in steady])
    fd_slope = least_squares_slope(xs, [m[2] for m in steady])
    rl = renderer.rtts_ms
    print(f"\nRSS slope {fmt(rss_slope, 3)} MiB/min, fd slope {fmt(fd_slope, 3)} /min (least squares over "
          f"minutes {steady[0][0]}..{steady[-1][0]}; minute 0 is before the load)")
    print("\n| good client | samples | p50 ms | p99 ms | p99.9 ms | max ms | errors |\n|---|---:|---:|---:|---:|---:|---:|")
    lat = w["latencies"]
    print(f"| ping every 10 ms | {len(lat)} | {fmt(h.percentile(lat, 50))} | {fmt(h.percentile(lat, 99))} | "
          f"{fmt(h.percentile(lat, 99.9))} | {fmt(max(lat) if lat else math.nan)} | {len(w['errors'])} |")
    print(f"| render 640x480 memfd, ~10/s | {len(rl)} | {fmt(h.percentile(rl, 50))} | {fmt(h.percentile(rl, 99))} | "
          f"{fmt(h.percentile(rl, 99.9))} | {fmt(max(rl) if rl else math.nan)} | {sum(renderer.errors.values())} |")
    print("\n| attack | outcomes |\n|---|---|")
    for name, c in outcomes.items():
        print(f"| {name} | {', '.join(f'{k} {v}' for k, v in c.items())} |")
    print(f"\ndaemon: {'alive' if alive else 'DIED'} at the end; SIGTERM -> exit {rc} in {fmt(secs, 2)} s")
    broken = sum(v for c in outcomes.values() for k, v in c.items() if k != "held")
    ping_max = max(lat) if lat else math.nan
    reasons = [why for bad, why in (
        (not alive, "the daemon died"), (rc != 0, f"exit status {rc} on SIGTERM"),
        (bool(w["errors"]), f"{len(w['errors'])} good-client ping errors"),
        (ping_max > h.PING_LIMIT_S * 1000, f"a ping waited {fmt(ping_max, 0)} ms"),
        (rss_slope > 2.0, "RSS grows > 2 MiB/min"), (fd_slope > 0.5, "fds grow > 0.5/min"),
        (broken > 0, f"{broken} attack runs broke a bound or raised")) if bad]
    print("soak: " + ("passed" if not reasons else "FAILED: " + "; ".join(reasons)))
    return 0 if not reasons else 1


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mode", nargs="?", default="bench", choices=["bench", "soak", "throughput"])
    p.add_argument("--envmapd", default=None, help="the daemon binary (default: $ENVMAPD_BINARY, else build/)")
    p.add_argument("--reps", type=int, default=3, help="repetitions (medians are reported)")
    p.add_argument("--seconds", type=float, default=5.0, help="length of each rendering measurement")
    p.add_argument("--csv", default=os.path.join(os.environ.get("OUT_DIR", "out"), "bench", "load.csv"))
    p.add_argument("--only", nargs="*", help="only the attacks whose name contains one of these")
    p.add_argument("--minutes", type=float, default=10.0, help="soak: how long")
    p.add_argument("--triangles", type=int, nargs="*", default=[100000, 1000000], help="throughput: sphere tessellations")
    p.add_argument("--readback", choices=["auto", "direct", "pixel-buffer"], default=None,
                   help="throughput: both daemons' --readback (default: theirs, auto)")
    args = p.parse_args()
    args.envmapd = args.envmapd or h.binary_path()
    if not args.envmapd:
        p.error("no envmapd binary: pass --envmapd or set ENVMAPD_BINARY")
    if args.mode == "throughput":
        return throughput(args)
    return soak(args) if args.mode == "soak" else bench(args)


if __name__ == "__main__":
    sys.exit(main())
