#!/usr/bin/env python3
"""A thin client's round trip against fetching frames, from the outside (Python 3.11 standard library
and client/python only).

    bench/thin_client_bench.py [--envmapd PATH] [--reps 3] [--poses 40] [--csv out/bench/thin_client.csv]

`scripts/dev thinbench` runs it. One envmapd on a temporary socket (its defaults: the built-in room and
sphere, --backend egl-surfaceless unless --backend says otherwise), one version 2 connection. Per
repetition:

  * the thin client: get_atlas once (raw RGBA8 inline, and PNG inline), then get_uvs per pose
    (projective UVs for the atlas's layout, face size and gutter: what client/web and
    client/examples/thin_client draw with plain 2D texturing), on a bare second connection so that
    the reply in hand is timed apart from the Python client's decoding of it into objects;
  * the frame client, at 512x512 and 1920x1080: render per pose, atlas-proj (the frame the thin
    client draws itself), raw RGBA8 inline, PNG inline, and raw RGBA8 in a sealed memfd (mapped and
    every page touched, then released).

Every pose is a new eye on an orbit around the mirror, so every get_uvs and every frame generates its
UV buffer afresh (a moving viewer; the daemon's UV reuse never hits). Milliseconds are request sent to
reply in hand (frames: decoded, a copy of the bytes; memfd: mapped and touched), per pose; bytes are whole frames through the socket
in both directions (Client.bytes_sent / bytes_received), plus the memfd's image for memfd frames. The
thin client's own drawing is not in it (it runs on the client's GPU; tests/browser and
client_thin_client_matches_atlas_proj check what it draws). Medians over the poses of a repetition,
then over repetitions; a markdown table on stdout (docs/benchmarks.md's), every repetition in the CSV.
"""

from __future__ import annotations

import argparse
import csv
import math
import mmap
import os
import pathlib
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Callable, Dict, List, Tuple

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(REPO / "client" / "python"))

import envmapd_client as ec  # noqa: E402

SIZES = [(512, 512), (1920, 1080)]
PAGE = 4096


def orbit_eye(i: int, poses: int) -> Tuple[float, float, float]:
    """Pose i of `poses`: once round the sphere at radius 3.2, 1.2 above it (envmapd's default pose at i = 0)."""
    a = 2 * math.pi * i / poses + math.atan2(0.6, 3.2)
    r = math.hypot(0.6, 3.2)
    return (r * math.sin(a), 1.2, r * math.cos(a))


def start_daemon(binary: str, backend: str, tmp: str) -> Tuple[subprocess.Popen[bytes], str]:
    sock = os.path.join(tmp, "envmapd.sock")
    log = open(os.path.join(tmp, "envmapd.log"), "wb")
    proc = subprocess.Popen([binary, "--socket", sock, "--backend", backend], stdout=log, stderr=log)
    deadline = time.monotonic() + 30
    while True:
        try:
            ec.Client.connect_unix(sock, timeout=5).close()
            return proc, sock
        except OSError:
            if proc.poll() is not None or time.monotonic() > deadline:
                proc.kill()
                raise SystemExit(f"envmapd did not start; see {log.name}")
            time.sleep(0.05)


class RawConnection:
    """A second, bare version 2 connection for get_uvs: the reply's bytes in hand, without the Python
    client's decoding (a C++ or browser thin client reads the vertex array as it is; turning 48-byte
    vertices into Python objects is the Python client's own cost, measured apart)."""

    def __init__(self, path: str):
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM | socket.SOCK_CLOEXEC)
        self.sock.settimeout(120)
        self.sock.connect(path)
        self.next_id = 1
        header, body = self.call(lambda rid: ec.encode_hello(rid, "thin-client-bench-raw", 2, 2))
        if header.msg_type != ec.MessageType.HELLO_REPLY or ec.decode_hello_reply(body).version != 2:
            raise SystemExit("the daemon does not speak protocol version 2")

    def call(self, encode: Callable[[int], bytes]) -> Tuple[ec.FrameHeader, bytes]:
        rid = self.next_id
        self.next_id += 1
        self.sock.sendall(encode(rid))
        header = ec.decode_header(self.read(ec.HEADER_SIZE))
        body = self.read(header.body_length)
        if header.msg_type == ec.MessageType.ERROR:
            raise SystemExit(f"daemon error: {ec.decode_error(body)}")
        return header, body

    def read(self, n: int) -> bytes:
        chunks = bytearray()
        while len(chunks) < n:
            chunk = self.sock.recv(min(n - len(chunks), 1 << 20))
            if not chunk:
                raise SystemExit("the daemon closed the connection")
            chunks += chunk
        return bytes(chunks)

    def close(self) -> None:
        self.sock.close()


class Meter:
    """Milliseconds and bytes of one call on a client: socket bytes both ways, plus what the call
    returns (the image bytes that came in a memfd)."""

    def __init__(self, client: ec.Client):
        self.client = client

    def measure(self, call: Callable[[], int]) -> Tuple[float, int]:
        sent, received = self.client.bytes_sent, self.client.bytes_received
        start = time.perf_counter()
        extra = call()
        ms = (time.perf_counter() - start) * 1e3
        return ms, self.client.bytes_sent - sent + self.client.bytes_received - received + extra


def touch_pages(data: mmap.mmap) -> int:
    """Reads one byte of every page of a mapped memfd (what a client that uses the image pays)."""
    return sum(data[offset] for offset in range(0, len(data), PAGE))


def one_repetition(client: ec.Client, raw: RawConnection, poses: int) -> Dict[str, Tuple[float, float]]:
    """{row: (median ms, median bytes)} for one repetition."""
    m = Meter(client)
    out: Dict[str, Tuple[float, float]] = {}
    atlas_holder: List[ec.Atlas] = []

    def atlas_raw() -> int:
        atlas_holder.append(client.get_atlas(ec.ImageFormat.RAW_RGBA8, ec.Delivery.INLINE))
        return 0

    out["atlas raw"] = m.measure(atlas_raw)
    out["atlas png"] = m.measure(lambda: (client.get_atlas(ec.ImageFormat.PNG, ec.Delivery.INLINE), 0)[1])
    atlas = atlas_holder[0]
    uv_ms: List[float] = []
    decode_ms: List[float] = []
    uv_bytes: List[int] = []
    for i in range(poses):
        uv_request = ec.GetUvs(eye=orbit_eye(i, poses), uv_kind=ec.UvKind.PROJECTIVE, atlas_layout=atlas.atlas_layout,
                               face_size=atlas.face_size, gutter=atlas.gutter)
        request_size = len(ec.encode_get_uvs(1, uv_request))  # the call encodes it again with its own id
        start = time.perf_counter()
        header, body = raw.call(lambda rid: ec.encode_get_uvs(rid, uv_request))
        in_hand = time.perf_counter()
        ec.decode_uv_buffer(body, version=2)
        decoded = time.perf_counter()
        if header.msg_type != ec.MessageType.UV_BUFFER:
            raise SystemExit(f"get_uvs answered with type {header.msg_type:#06x}")
        uv_ms.append((in_hand - start) * 1e3)
        decode_ms.append((decoded - in_hand) * 1e3)
        uv_bytes.append(request_size + ec.HEADER_SIZE + header.body_length)
    out["get_uvs"] = (statistics.median(uv_ms), statistics.median(uv_bytes))
    out["get_uvs python decode"] = (statistics.median(decode_ms), 0)

    for width, height in SIZES:
        for name, fmt, delivery in [("raw inline", ec.ImageFormat.RAW_RGBA8, ec.Delivery.INLINE),
                                    ("png inline", ec.ImageFormat.PNG, ec.Delivery.INLINE),
                                    ("raw memfd", ec.ImageFormat.RAW_RGBA8, ec.Delivery.MEMFD)]:
            times: List[float] = []
            sizes: List[int] = []
            for i in range(poses):
                request = ec.Render(eye=orbit_eye(i, poses), width=width, height=height, mode=ec.RenderMode.ATLAS_PROJ,
                                    image_format=fmt, delivery=delivery)
                frames: List[ec.Frame] = []

                def render() -> int:
                    frame = client.render(request)
                    frames.append(frame)
                    if isinstance(frame.data, mmap.mmap):  # memfd delivery
                        touch_pages(frame.data)
                        return frame.byte_length
                    return 0

                ms, n = m.measure(render)
                frame = frames[0]
                if isinstance(frame.data, mmap.mmap):  # released outside the timing
                    frame.data.close()
                    client.release_frame(frame.sequence)
                times.append(ms)
                sizes.append(n)
            out[f"frame {name} {width}x{height}"] = (statistics.median(times), statistics.median(sizes))
    return out


def fmt_bytes(n: float) -> str:
    if n >= 1 << 20:
        return f"{n / (1 << 20):.2f} MiB"
    if n >= 1 << 10:
        return f"{n / (1 << 10):.1f} KiB"
    return f"{n:.0f} B"


def report(medians: Dict[str, Tuple[float, float]], atlas: ec.Atlas, uvs: ec.UvBuffer, poses: int, reps: int) -> None:
    uv_ms, uv_b = medians["get_uvs"]
    decode_ms = medians["get_uvs python decode"][0]
    print(f"Atlas {atlas.width}x{atlas.height} ({ec.AtlasLayout(atlas.atlas_layout).name.lower()}, faces "
          f"{atlas.face_size}, gutter {atlas.gutter}); UV buffer of {len(uvs.vertices)} vertices, "
          f"{len(uvs.indices) // 3} triangles ({uvs.triangles_in} in); medians of {poses} poses, then of {reps} "
          "repetitions.\n")
    header = "| per pose | " + " | ".join(f"bytes {w}x{h} | ms {w}x{h}" for w, h in SIZES) + " |"
    print(header)
    print("|---|" + "---:|---:|" * len(SIZES))
    print("| thin client: `get_uvs` (atlas fetched once), reply in hand | " +
          " | ".join(f"{fmt_bytes(uv_b)} | {uv_ms:.2f}" for _ in SIZES) + " |")
    print("| … and decoded into Python objects (`decode_uv_buffer`) | " +
          " | ".join(f"{fmt_bytes(uv_b)} | {uv_ms + decode_ms:.2f}" for _ in SIZES) + " |")
    for name in ["raw inline", "png inline", "raw memfd"]:
        cells = []
        for w, h in SIZES:
            ms, b = medians[f"frame {name} {w}x{h}"]
            cells.append(f"{fmt_bytes(b)} | {ms:.2f}")
        label = {"raw inline": "frame, raw RGBA8 inline", "png inline": "frame, PNG inline",
                 "raw memfd": "frame, raw RGBA8 memfd (image in the fd, mapped and touched)"}[name]
        print(f"| {label} | " + " | ".join(cells) + " |")
    print()
    for key, label in [("atlas raw", "raw RGBA8"), ("atlas png", "PNG")]:
        ms, b = medians[key]
        print(f"- once: `get_atlas` {label} inline: {fmt_bytes(b)}, {ms:.1f} ms")
    raw_atlas_b = medians["atlas raw"][1]
    png_atlas_b = medians["atlas png"][1]
    for w, h in SIZES:
        fb = medians[f"frame png inline {w}x{h}"][1]
        rb = medians[f"frame raw inline {w}x{h}"][1]
        png_side = (f"is paid back after {png_atlas_b / (fb - uv_b):.1f} poses against PNG frames" if fb > uv_b else
                    "is never paid back against PNG frames (one is no larger than a UV buffer here)")
        raw_side = (f"after {raw_atlas_b / (rb - uv_b):.1f} poses against raw frames" if rb > uv_b else
                    "never against raw frames")
        print(f"- {w}x{h}, in bytes: a PNG atlas {png_side}; a raw atlas {raw_side}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--envmapd", default=os.environ.get("ENVMAPD_BINARY", str(REPO / "build" / "daemon" / "server" / "envmapd")))
    p.add_argument("--backend", default="egl-surfaceless")
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--poses", type=int, default=40)
    p.add_argument("--csv", default=os.path.join(os.environ.get("OUT_DIR", "out"), "bench", "thin_client.csv"))
    args = p.parse_args()
    if args.reps < 1 or args.poses < 1:
        p.error("--reps and --poses must be at least 1")
    with tempfile.TemporaryDirectory(prefix="envmapd-thin-") as tmp:
        proc, sock = start_daemon(args.envmapd, args.backend, tmp)
        try:
            with ec.Client.connect_unix(sock, timeout=120) as client:
                if client.hello("thin-client-bench").version < 2:
                    raise SystemExit("the daemon does not speak protocol version 2 (get_atlas)")
                atlas = client.get_atlas(ec.ImageFormat.RAW_RGBA8)
                uvs = client.get_uvs(ec.GetUvs(eye=orbit_eye(0, args.poses), uv_kind=ec.UvKind.PROJECTIVE,
                                               atlas_layout=atlas.atlas_layout, face_size=atlas.face_size,
                                               gutter=atlas.gutter))
                raw = RawConnection(sock)
                try:
                    one_repetition(client, raw, 2)  # warm-up: GL programs, first frames of each size
                    runs = []
                    for rep in range(args.reps):
                        runs.append(one_repetition(client, raw, args.poses))
                        print(f"repetition {rep + 1}/{args.reps} done", file=sys.stderr)
                finally:
                    raw.close()
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    medians = {k: (statistics.median(r[k][0] for r in runs), statistics.median(r[k][1] for r in runs)) for k in runs[0]}
    pathlib.Path(args.csv).parent.mkdir(parents=True, exist_ok=True)
    with open(args.csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["repetition", "row", "ms_median", "bytes_median"])
        for i, r in enumerate(runs):
            for k, (ms, b) in r.items():
                w.writerow([i, k, f"{ms:.4f}", f"{b:.0f}"])
        for k, (ms, b) in medians.items():
            w.writerow(["median", k, f"{ms:.4f}", f"{b:.0f}"])
    report(medians, atlas, uvs, args.poses, args.reps)
    return 0


if __name__ == "__main__":
    sys.exit(main())
