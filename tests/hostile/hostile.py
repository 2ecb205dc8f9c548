"""Hostile-client harness for envmapd: the daemon under test, raw connections, the good client, the
attacks and what is measured while they run. Python 3.11 standard library only.

Used by tests/hostile/test_hostile.py (pytest, ctest label `hostile`) and bench/load_bench.py
(`scripts/dev loadbench`, `scripts/dev soak`). Also a script, for the processes that must run under
another uid:

    python3 hostile.py good-client SOCKET [INTERVAL_MS]   # pings, one 24-byte record per answer on stdout
    python3 hostile.py oneshot SOCKET ACTION              # hello-ping | upload-mesh: one JSON line

(the tests fork these instead, and drop to uid/gid 65534 in the child: nothing is read from disk there).
Encoding and decoding come from client/python/envmapd_client (read only). Names the v2 protocol adds
(over_budget, not_owner, timed_out, release_frame, ...) are looked up there lazily, with the numbers
of the contract as fallback, so this file works with the v1 module of today and the v2 one to come.

What is measured, and the bounds the tests hold the daemon to (documented in bench/README.md):
  * the good client: a separate process under uid/gid 65534 (when run as root), one connection, a
    ping every 10 ms; each answer's round trip. No ping may wait longer than PING_LIMIT_S (1 s).
  * the daemon: VmRSS and RssShmem (/proc/PID/status), the peak also from VmHWM after a reset
    (clear_refs 5), the fd count (/proc/PID/fd), CPU time (/proc/PID/stat), and the system's Shmem
    (/proc/meminfo), sampled every 20 ms.
  * bounds: peak RSS <= memory budget + start-up RSS + PEAK_MARGIN (96 MiB); after the attack (polled
    for up to SETTLE_S, 5 s) the fd count is back to what it was before it and RSS within AFTER_MARGIN
    (64 MiB) of what it was before it; after all attacks on one daemon RSS is within AFTER_MARGIN of
    the start-up RSS (the tests' last check). Start-up RSS: after start and one request of each kind.
"""

from __future__ import annotations

import array
import collections
import dataclasses
import errno
import json
import math
import os
import pathlib
import re
import select
import selectors
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import traceback
import zlib
from typing import Callable, Dict, List, Optional, Sequence, Tuple

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[1]
_CLIENT_DIR = REPO / "client" / "python"
if str(_CLIENT_DIR) not in sys.path:
    sys.path.insert(0, str(_CLIENT_DIR))

import envmapd_client as ec  # noqa: E402

KiB = 1 << 10
MiB = 1 << 20
GiB = 1 << 30

PING_LIMIT_S = 1.0           # no good-client ping may wait longer, during any attack
PEAK_MARGIN = 96 * MiB       # peak RSS <= budget + start-up RSS + this
AFTER_MARGIN = 64 * MiB      # RSS after an attack <= start-up RSS + this
SHMEM_MARGIN = 32 * MiB      # memfd attack: Shmem delta <= max_memfd_frames * frame + this
BODY_RSS_MARGIN = 32 * MiB   # an announced-but-refused body may not grow RSS by more than this
SETTLE_S = 5.0               # how long "after" waits for fds and RSS to come back
MIN_WINDOW_S = 0.3           # the shortest measured window (so that the good client pinged in it)
SAMPLE_S = 0.020
GOOD_UID = 65534             # nobody/nogroup

# ---- protocol names, looked up lazily --------------------------------------------------------------

_CODE_FALLBACK = {
    "bad_magic": 1, "frame_too_large": 3, "unknown_message_type": 16, "truncated_body": 18,
    "trailing_bytes": 19, "invalid_field": 21, "limit_exceeded": 23, "unsupported_version": 32,
    "hello_required": 33, "unknown_mesh_id": 35, "stale_mesh_id": 36, "image_decode_failed": 40,
    "not_ready": 41, "busy": 42, "superseded": 43, "shutting_down": 44, "over_budget": 45, "not_owner": 46,
    "timed_out": 47, "internal": 63,
}


def code(name: str) -> int:
    """An error code by its SPEC name: from envmapd_client.ErrorCode when it has it, else the contract's."""
    member = getattr(ec.ErrorCode, name.upper(), None)
    return int(member) if member is not None else _CODE_FALLBACK[name]


def code_name(value: Optional[int]) -> str:
    if value is None:
        return "-"
    try:
        return ec.ErrorCode(value).name.lower()
    except ValueError:
        for k, v in _CODE_FALLBACK.items():
            if v == value:
                return k
        return f"code{value}"


def msg_type(name: str) -> Optional[int]:
    member = getattr(ec.MessageType, name.upper(), None)
    return int(member) if member is not None else None


T_HELLO, T_SELECT, T_UPLOAD_MESH, T_UPLOAD_ENV = 0x0001, 0x0002, 0x0003, 0x0004
T_RENDER, T_GET_UVS, T_GET_STATS, T_PING, T_RELEASE_MESH = 0x0005, 0x0006, 0x0007, 0x0008, 0x0009
T_ACK, T_HELLO_REPLY, T_MESH_UPLOADED, T_FRAME = 0x8000, 0x8001, 0x8003, 0x8005
T_UV_BUFFER, T_STATS, T_PONG, T_ERROR = 0x8006, 0x8007, 0x8008, 0x80FF
T_UNKNOWN = 0x0077           # no such request type in any version we know of


def header(msg_type_: int, request_id: int, body_length: int, flags: int = 0) -> bytes:
    return ec.HEADER.pack(ec.MAGIC, ec.FRAME_VERSION, msg_type_, flags, body_length, request_id)


def parse_size(text: str) -> int:
    """'256M', '1G', '4096', '512K' -> bytes (binary suffixes, as the daemon reads them)."""
    m = re.fullmatch(r"\s*(\d+)\s*([KMG]?)(i?B)?\s*", str(text), re.I)
    if not m:
        raise ValueError(f"not a size: {text!r}")
    return int(m.group(1)) << {"": 0, "K": 10, "M": 20, "G": 30}[m.group(2).upper()]


def percentile(values: Sequence[float], p: float) -> float:
    """Nearest-rank percentile (p in 0..100); nan for no values."""
    if not values:
        return math.nan
    s = sorted(values)
    k = max(0, min(len(s) - 1, math.ceil(p / 100.0 * len(s)) - 1))
    return s[k]


# ---- /proc ----------------------------------------------------------------------------------------


def _status_kib(pid: int, field: str) -> int:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) * KiB
    except (FileNotFoundError, ProcessLookupError):
        pass
    return 0


def proc_status(pid: int) -> Dict[str, int]:
    out = {}
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                key, _, rest = line.partition(":")
                if key in ("VmRSS", "RssShmem", "VmHWM", "RssAnon", "Threads"):
                    parts = rest.split()
                    out[key] = int(parts[0]) * (KiB if key != "Threads" else 1)
    except (FileNotFoundError, ProcessLookupError):
        pass
    return out


def fd_count(pid: int) -> int:
    try:
        return len(os.listdir(f"/proc/{pid}/fd"))
    except (FileNotFoundError, ProcessLookupError):
        return -1


def cpu_seconds(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return 0.0


def meminfo_shmem() -> int:
    with open("/proc/meminfo") as f:
        for line in f:
            if line.startswith("Shmem:"):
                return int(line.split()[1]) * KiB
    return 0


def reset_peak_rss(pid: int) -> bool:
    """VmHWM := VmRSS (Linux >= 4.0, root or the owner)."""
    try:
        with open(f"/proc/{pid}/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


@dataclasses.dataclass
class Snapshot:
    rss: int
    rss_shmem: int
    fds: int
    shmem: int
    cpu: float
    t: float

    @classmethod
    def of(cls, pid: int) -> "Snapshot":
        st = proc_status(pid)
        return cls(st.get("VmRSS", 0), st.get("RssShmem", 0), fd_count(pid), meminfo_shmem(), cpu_seconds(pid),
                   time.monotonic())


class Sampler:
    """Samples the daemon every SAMPLE_S on a thread; keeps the peaks and every sample."""

    def __init__(self, pid: int, interval: float = SAMPLE_S):
        self.pid = pid
        self.interval = interval
        self.samples: List[Snapshot] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="sampler", daemon=True)
        self.hwm_reset = False

    def __enter__(self) -> "Sampler":
        self.hwm_reset = reset_peak_rss(self.pid)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def _run(self) -> None:
        while not self._stop.is_set():
            self.samples.append(Snapshot.of(self.pid))
            self._stop.wait(self.interval)

    def stop(self) -> None:
        if not self._stop.is_set():
            self._stop.set()
            self._thread.join()
            self.samples.append(Snapshot.of(self.pid))
            self.hwm = _status_kib(self.pid, "VmHWM") if self.hwm_reset else 0

    def peak(self, attr: str) -> int:
        return max((getattr(s, attr) for s in self.samples), default=0)

    @property
    def peak_rss(self) -> int:
        return max(self.peak("rss"), getattr(self, "hwm", 0))


# ---- connections ----------------------------------------------------------------------------------


class Closed(Exception):
    """The daemon closed the connection (how: 'eof' or 'reset')."""

    def __init__(self, how: str):
        super().__init__(f"connection closed ({how})")
        self.how = how


@dataclasses.dataclass
class Msg:
    msg_type: int
    flags: int
    request_id: int
    body: bytes
    fd: Optional[int] = None
    t: float = 0.0

    @property
    def is_error(self) -> bool:
        return self.msg_type == T_ERROR

    @property
    def code(self) -> Optional[int]:
        if not self.is_error:
            return None
        return struct.unpack_from("<I", self.body, 0)[0] if len(self.body) >= 4 else -1

    @property
    def text(self) -> str:
        if not self.is_error:
            return ""
        try:
            return ec.decode_error(self.body)[2]
        except Exception as e:  # noqa: BLE001 - shown, never branched on
            return f"<undecodable error: {e}>"

    def describe(self) -> str:
        if self.is_error:
            return f"error {self.code} ({code_name(self.code)}) rid={self.request_id}: {self.text}"
        return f"type {self.msg_type:#06x} rid={self.request_id} {len(self.body)} B"

    def close_fd(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


class DaemonError(Exception):
    def __init__(self, msg: Msg):
        super().__init__(msg.describe())
        self.msg = msg
        self.code = msg.code


class Conn:
    """One raw connection: frames in and out, fds received with SCM_RIGHTS kept in a FIFO (SPEC §6).
    Nothing here is pipelined on its own; attacks send what they like with send()."""

    def __init__(self, path: str, timeout: float = 10.0):
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM | socket.SOCK_CLOEXEC)
        self.sock.settimeout(timeout)
        deadline = time.monotonic() + timeout
        while True:
            try:
                self.sock.connect(path)
                break
            except BlockingIOError:
                # A full listen backlog: a Unix socket with a timeout says EAGAIN at once. Wait for the
                # daemon to accept, as a blocking connect would.
                if time.monotonic() > deadline:
                    self.sock.close()
                    raise
                time.sleep(0.002)
            except OSError:
                self.sock.close()
                raise
        self.timeout = timeout
        self.buf = bytearray()
        self.fds: collections.deque = collections.deque()
        self.pending: Dict[int, Msg] = {}
        self.unsolicited: List[Msg] = []   # request id 0 errors
        self.closed_how: Optional[str] = None
        self._rid = 0
        self.version = 1
        self.hello_reply = None

    def fileno(self) -> int:
        return self.sock.fileno()

    def rid(self) -> int:
        self._rid += 1
        return self._rid

    def close(self) -> None:
        while self.fds:
            os.close(self.fds.popleft())
        for m in self.pending.values():
            m.close_fd()
        self.pending.clear()
        if self.sock is not None:
            self.sock.close()
            self.sock = None

    def __enter__(self) -> "Conn":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def send(self, data) -> None:
        self.sock.sendall(data)

    # -- receiving --

    def _recv_some(self, deadline: Optional[float]) -> None:
        if self.closed_how:
            raise Closed(self.closed_how)
        if deadline is not None:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no answer in time")
            self.sock.settimeout(left)
        else:
            self.sock.settimeout(None)
        try:
            data, anc, mflags, _ = self.sock.recvmsg(1 << 20, socket.CMSG_SPACE(16 * 4), socket.MSG_CMSG_CLOEXEC)
        except socket.timeout:
            raise TimeoutError("no answer in time") from None
        except ConnectionResetError:
            self.closed_how = "reset"
            raise Closed("reset") from None
        for level, kind, payload in anc:
            if level == socket.SOL_SOCKET and kind == socket.SCM_RIGHTS:
                fds = array.array("i")
                fds.frombytes(payload[:len(payload) - len(payload) % 4])
                self.fds.extend(fds)
        if not data:
            self.closed_how = "eof"
            raise Closed("eof")
        self.buf += data

    def _take(self, n: int, deadline: Optional[float]) -> bytes:
        while len(self.buf) < n:
            self._recv_some(deadline)
        out = bytes(self.buf[:n])
        del self.buf[:n]
        return out

    def read_msg(self, timeout: Optional[float] = None) -> Msg:
        deadline = None if timeout is None else time.monotonic() + timeout
        hdr = self._take(ec.HEADER_SIZE, deadline)
        magic, _ver, mtype, flags, blen, rid = ec.HEADER.unpack(hdr)
        if magic != ec.MAGIC:
            raise ec.ProtocolError(f"bad magic {magic!r} from the daemon")
        body = self._take(blen, deadline)
        fd = None
        if flags & ec.FLAG_FD_ATTACHED:
            fd = self.fds.popleft() if self.fds else None
        m = Msg(mtype, flags, rid, body, fd, time.monotonic())
        if rid == 0:
            self.unsolicited.append(m)
        return m

    def wait(self, rid: int, timeout: Optional[float] = None) -> Msg:
        """The answer to request `rid`; answers to others are kept; a request-id-0 error is returned too
        (the daemon closes after it)."""
        if rid in self.pending:
            return self.pending.pop(rid)
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            m = self.read_msg(None if deadline is None else max(0.0, deadline - time.monotonic()))
            if m.request_id == rid or m.request_id == 0:
                return m
            self.pending[m.request_id] = m

    def call(self, frame_for_rid: Callable[[int], bytes], timeout: Optional[float] = None) -> Msg:
        rid = self.rid()
        self.send(frame_for_rid(rid))
        return self.wait(rid, self.timeout if timeout is None else timeout)

    def expect(self, frame_for_rid: Callable[[int], bytes], reply_type: int, timeout: Optional[float] = None) -> Msg:
        m = self.call(frame_for_rid, timeout)
        if m.is_error:
            m.close_fd()
            raise DaemonError(m)
        if m.msg_type != reply_type:
            m.close_fd()
            raise ec.ProtocolError(f"expected {reply_type:#06x}, got {m.describe()}")
        return m

    def read_until_close(self, timeout: float) -> Tuple[List[Msg], str, float]:
        """Every frame until the daemon closes: (frames, 'eof' | 'reset' | 'timeout', when)."""
        deadline = time.monotonic() + timeout
        frames = []
        while True:
            try:
                m = self.read_msg(max(0.0, deadline - time.monotonic()))
                m.close_fd()
                frames.append(m)
            except Closed as c:
                return frames, c.how, time.monotonic()
            except TimeoutError:
                return frames, "timeout", time.monotonic()

    # -- requests --

    def hello(self, name: str = "hostile", max_version: int = 1) -> "ec.HelloReply":
        m = self.call(lambda rid: ec.encode_hello(rid, name, 1, max_version))
        if m.is_error:
            raise DaemonError(m)
        self.version = struct.unpack_from("<I", m.body, 0)[0]
        known = getattr(ec, "PROTOCOL_VERSION", 1)
        self.hello_reply = ec.decode_hello_reply(m.body) if self.version <= known else None
        return self.hello_reply

    def ping(self, payload: int = 0, timeout: Optional[float] = None) -> int:
        m = self.expect(lambda rid: ec.encode_ping(rid, payload), T_PONG, timeout)
        return struct.unpack("<Q", m.body)[0]

    def stats(self) -> dict:
        return ec.decode_stats(self.expect(ec.encode_get_stats, T_STATS).body)


def connect(path: str, name: str = "hostile", timeout: float = 10.0) -> Conn:
    c = Conn(path, timeout)
    try:
        c.hello(name)
    except BaseException:
        c.close()
        raise
    return c


def wait_all_closed(conns: Sequence[Conn], timeout: float) -> Dict[int, Tuple[List[Msg], str, float]]:
    """Reads every connection until the daemon closes it (or timeout), all at once: {index: (frames,
    how, when)}. Frames are decoded headers with bodies; fds are closed."""
    sel = selectors.DefaultSelector()
    out: Dict[int, Tuple[List[Msg], str, float]] = {}
    frames: Dict[int, List[Msg]] = {i: [] for i in range(len(conns))}
    for i, c in enumerate(conns):
        c.sock.setblocking(False)
        sel.register(c.sock, selectors.EVENT_READ, i)
    deadline = time.monotonic() + timeout
    while len(out) < len(conns):
        left = deadline - time.monotonic()
        if left <= 0:
            break
        for key, _ in sel.select(min(left, 0.1)):
            i = key.data
            c = conns[i]
            try:
                data, anc, _, _ = c.sock.recvmsg(65536, socket.CMSG_SPACE(16 * 4), socket.MSG_CMSG_CLOEXEC)
                how = None if data else "eof"
            except (BlockingIOError, InterruptedError):
                continue
            except ConnectionResetError:
                data, anc, how = b"", [], "reset"
            for level, kind, payload in anc:
                if level == socket.SOL_SOCKET and kind == socket.SCM_RIGHTS:
                    for fd in array.array("i", payload[:len(payload) - len(payload) % 4]):
                        os.close(fd)
            c.buf += data
            while len(c.buf) >= ec.HEADER_SIZE:
                _m, _v, mt, fl, bl, rid = ec.HEADER.unpack_from(c.buf, 0)
                if len(c.buf) < ec.HEADER_SIZE + bl:
                    break
                frames[i].append(Msg(mt, fl, rid, bytes(c.buf[ec.HEADER_SIZE:ec.HEADER_SIZE + bl]), None,
                                     time.monotonic()))
                del c.buf[:ec.HEADER_SIZE + bl]
            if how:
                out[i] = (frames[i], how, time.monotonic())
                sel.unregister(c.sock)
    for i in range(len(conns)):
        if i not in out:
            out[i] = (frames[i], "timeout", time.monotonic())
    sel.close()
    for c in conns:
        if c.sock is not None:
            c.sock.setblocking(True)
    return out


# ---- request builders -----------------------------------------------------------------------------

DEFAULT_EYE = (0.6, 1.2, 3.2)


def render_frame(width: int, height: int, mode: int = 1, fmt: int = 0, delivery: int = 0,
                 eye: Sequence[float] = DEFAULT_EYE) -> Callable[[int], bytes]:
    r = ec.Render(eye=eye, width=width, height=height, mode=mode, image_format=fmt, delivery=delivery)
    return lambda rid: ec.encode_render(rid, r)


def get_uvs_frame(eye: Sequence[float] = DEFAULT_EYE, face_size: int = 256) -> Callable[[int], bytes]:
    g = ec.GetUvs(eye=eye, cull_backfaces=True, face_size=face_size, gutter=2)
    return lambda rid: ec.encode_get_uvs(rid, g)


def select_default_sphere(rid: int) -> bytes:
    """The daemon's default mirror: a unit UV sphere of ~4000 triangles in the built-in room."""
    return ec.encode_select_scene(rid, ec.ObjectKind.UV_SPHERE, [32, 64, 1.0], ec.RoomKind.BUILTIN_ROOM, 5.0)


def select_mesh(index: int, generation: int) -> Callable[[int], bytes]:
    return lambda rid: ec.encode_select_scene(rid, ec.ObjectKind.UPLOADED_MESH, [index, generation],
                                              ec.RoomKind.BUILTIN_ROOM, 5.0)


# ---- meshes: a 65536-vertex unit sphere, repeated K times ---------------------------------------------

_TILE_RINGS, _TILE_SEGMENTS = 256, 256
TILE_VERTICES = _TILE_RINGS * _TILE_SEGMENTS            # 65536: indices of copy k are base + k << 16
TILE_INDICES = 6 * (_TILE_RINGS - 1) * _TILE_SEGMENTS   # 391680
TILE_BYTES = TILE_VERTICES * 24 + TILE_INDICES * 4      # ~3.0 MiB of body per copy
_tile_cache: Dict[str, object] = {}


def _tile():
    """(positions bytes, base indices as u16) of one unit sphere; normals = positions (radius 1)."""
    if "tile" not in _tile_cache:
        pos = array.array("f")
        for i in range(_TILE_RINGS):
            phi = math.pi * (i + 0.5) / _TILE_RINGS      # never exactly a pole: no zero normal
            y, r = math.cos(phi), math.sin(phi)
            for j in range(_TILE_SEGMENTS):
                th = 2 * math.pi * j / _TILE_SEGMENTS
                pos.extend((r * math.cos(th), y, r * math.sin(th)))
        idx = array.array("H")
        for i in range(_TILE_RINGS - 1):
            for j in range(_TILE_SEGMENTS):
                a, b = i * _TILE_SEGMENTS + j, i * _TILE_SEGMENTS + (j + 1) % _TILE_SEGMENTS
                c, d = a + _TILE_SEGMENTS, b + _TILE_SEGMENTS
                idx.extend((a, b, c, b, d, c))            # counter-clockwise seen from outside
        if sys.byteorder != "little":
            pos.byteswap(), idx.byteswap()
        _tile_cache["tile"] = (pos.tobytes(), idx)
    return _tile_cache["tile"]


def _tile_indices(k: int) -> bytes:
    """Copy k's indices: base | k << 16, built with slice assignment (C speed)."""
    _, base = _tile()
    out = array.array("H", bytes(4 * TILE_INDICES))
    out[0::2] = base
    out[1::2] = array.array("H", [k]) * TILE_INDICES
    return out.tobytes()


@dataclasses.dataclass
class MeshUpload:
    copies: int

    @property
    def vertex_count(self) -> int:
        return self.copies * TILE_VERTICES

    @property
    def index_count(self) -> int:
        return self.copies * TILE_INDICES

    @property
    def body_length(self) -> int:
        return 8 + self.vertex_count * 24 + self.index_count * 4   # every section is a multiple of 8

    def chunks(self, request_id: int):
        """The whole frame, in pieces of about 1.5 MiB (nothing near the whole body is ever in memory)."""
        pos, _ = _tile()
        yield header(T_UPLOAD_MESH, request_id, self.body_length) + struct.pack("<2I", self.vertex_count,
                                                                                  self.index_count)
        for _ in range(2):          # positions, then the same bytes as normals
            for _k in range(self.copies):
                yield pos
        for k in range(self.copies):
            yield _tile_indices(k)


def mesh_of_size(nbytes: int) -> MeshUpload:
    return MeshUpload(max(1, round(nbytes / TILE_BYTES)))


def small_mesh_frame(rid: int) -> bytes:
    """A tetrahedron (4 vertices, 12 indices)."""
    p = [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]
    return ec.encode_upload_mesh(rid, p, p, [0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2])


def upload_mesh(conn: Conn, mesh: MeshUpload, stop_after: Optional[int] = None, timeout: float = 60.0):
    """Streams the upload; returns the answer Msg, or None when it stopped after `stop_after` body bytes."""
    rid = conn.rid()
    sent = 0
    try:
        for piece in mesh.chunks(rid):
            if stop_after is not None and sent + len(piece) > stop_after + ec.HEADER_SIZE:
                conn.send(piece[:max(0, stop_after + ec.HEADER_SIZE - sent)])
                return None
            conn.send(piece)
            sent += len(piece)
    except OSError as e:
        # The daemon stopped reading (closed): its answer, if it sent one, is still in our buffer.
        m = conn.wait(rid, 2)
        m.notes = f"send failed after {sent / MiB:.0f} MiB: {e}"
        return m
    return conn.wait(rid, timeout)


def mesh_id(m: Msg) -> Tuple[int, int]:
    return struct.unpack("<2I", m.body)


# ---- PNG ------------------------------------------------------------------------------------------

_png_cache: Dict[int, bytes] = {}


def black_png(size: int) -> bytes:
    """A valid RGBA8 PNG of size x size black texels: tiny on the wire (~size²/256 bytes), size²·4 decoded."""
    if size not in _png_cache:
        def chunk(kind: bytes, data: bytes) -> bytes:
            return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        comp = zlib.compressobj(9)
        row = bytes(1 + 4 * size)   # filter byte 0, then the row
        idat = b"".join(comp.compress(row) for _ in range(size)) + comp.flush()
        _png_cache[size] = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", size, size, 8, 6, 0, 0, 0)) +
                            chunk(b"IDAT", idat) + chunk(b"IEND", b""))
    return _png_cache[size]


def six_face_frame(size: int) -> Callable[[int], bytes]:
    png = black_png(size)
    images = [ec.EnvironmentImage(ec.ImageFormat.PNG, size, size, png) for _ in range(6)]
    return lambda rid: ec.encode_upload_environment(rid, ec.EnvironmentLayout.SIX_FACES, images)


# ---- the daemon -----------------------------------------------------------------------------------

CONTRACT_FLAGS = ("--memory-budget", "--hello-timeout-ms", "--idle-timeout-ms", "--max-clients",
                  "--max-connections-per-peer", "--max-meshes-per-peer", "--max-memfd-frames",
                  "--max-frame-bytes", "--shutdown-timeout-ms")

# What the daemon is started with unless a test says otherwise (the contract's defaults where not).
DEFAULTS = {
    "--memory-budget": "256M",
    "--hello-timeout-ms": "1000",
    "--max-clients": "64",
    "--max-connections-per-peer": "16",
    "--max-meshes-per-peer": "8",
    "--max-memfd-frames": "4",
    "--shutdown-timeout-ms": "5000",
    # The attacks' figures are the one-sample frame's: the balanced preset's 2x2 target (kept between
    # frames, counted in the scene's footprint) and its refined buffers' estimates take budget the
    # 256M contract above was sized without.
    "--quality": "fast",
}
CONTRACT_DEFAULTS = {"--memory-budget": "512M", "--hello-timeout-ms": "5000", "--idle-timeout-ms": "0",
                     "--max-clients": "64", "--max-connections-per-peer": "16", "--max-meshes-per-peer": "8",
                     "--max-memfd-frames": "4", "--max-frame-bytes": str(512 * MiB),
                     "--shutdown-timeout-ms": "5000"}

_help_cache: Dict[str, str] = {}


def binary_path() -> Optional[str]:
    b = os.environ.get("ENVMAPD_BINARY")
    if b and os.access(b, os.X_OK):
        return b
    for cand in (REPO / "build-h" / "daemon" / "server" / "envmapd", REPO / "build" / "daemon" / "server" / "envmapd"):
        if os.access(cand, os.X_OK):
            return str(cand)
    return None


def help_text(binary: str) -> str:
    if binary not in _help_cache:
        p = subprocess.run([binary, "--help"], capture_output=True, text=True, timeout=30)
        _help_cache[binary] = p.stdout + p.stderr
    return _help_cache[binary]


def supported_flags(binary: str) -> set:
    return set(re.findall(r"--[A-Za-z0-9][-A-Za-z0-9]*", help_text(binary)))


class StartError(Exception):
    def __init__(self, message: str, no_gl: bool = False):
        super().__init__(message)
        self.no_gl = no_gl   # the daemon said it has no GL (exit 1 naming EGL/GL/OSMesa), not a bad command line


class Daemon:
    """envmapd on a temporary socket (mode 0666, in a directory others may enter). Flags the binary does
    not list in --help are dropped and remembered in `dropped` (the tests say so; one test fails on it)."""

    def __init__(self, binary: str, flags: Optional[Dict[str, Optional[str]]] = None, name: str = "envmapd"):
        self.binary = binary
        self.name = name
        self.flags = dict(DEFAULTS)
        self.flags.update(flags or {})
        self.flags = {k: v for k, v in self.flags.items() if v is not None}
        self.dropped: List[str] = []
        self.proc: Optional[subprocess.Popen] = None
        self.tmp = tempfile.TemporaryDirectory(prefix="envmapd-hostile-")
        os.chmod(self.tmp.name, 0o755)
        self.sock = os.path.join(self.tmp.name, "envmapd.sock")
        self.log_path = os.path.join(self.tmp.name, "envmapd.log")
        self.startup: Optional[Snapshot] = None
        self.exit_seconds: Optional[float] = None

    # effective settings (what the daemon was asked for, else the contract's defaults)
    def setting(self, flag: str) -> str:
        if flag in self.flags and flag not in self.dropped:
            return self.flags[flag]
        return CONTRACT_DEFAULTS[flag]

    @property
    def budget(self) -> int:
        return parse_size(self.setting("--memory-budget"))

    def ms(self, flag: str) -> float:
        return int(self.setting(flag)) / 1000.0

    def int_setting(self, flag: str) -> int:
        return int(self.setting(flag))

    @property
    def pid(self) -> int:
        return self.proc.pid

    def start(self, timeout: float = 60.0) -> "Daemon":
        known = supported_flags(self.binary)
        args = [self.binary, "--socket", self.sock, "--socket-mode", "0666", "--backend", "auto"]
        for flag, value in self.flags.items():
            if flag not in known:
                self.dropped.append(flag)
                continue
            args += [flag, value]
        self.args = args
        self.log = open(self.log_path, "w+")
        self.proc = subprocess.Popen(args, stdout=self.log, stderr=self.log, stdin=subprocess.DEVNULL)
        deadline = time.monotonic() + timeout
        while True:
            if self.proc.poll() is not None:
                log = self.log_tail()
                no_gl = self.proc.returncode == 1 and re.search(r"\bE?GL\b|EGL|OSMesa|OpenGL|backend", log) is not None
                raise StartError(f"envmapd exited ({self.proc.returncode}) during start-up: {log}", no_gl)
            if os.path.exists(self.sock):
                try:
                    connect(self.sock, "hostile-ready", 5).close()
                    break
                except (OSError, Closed, DaemonError, TimeoutError, ec.EnvmapdError):
                    pass
            if time.monotonic() > deadline:
                self.kill()
                raise StartError(f"envmapd did not answer hello in {timeout} s: {self.log_tail()}")
            time.sleep(0.02)
        return self

    def warm_up(self) -> None:
        """One of each kind of work, so that lazily built state (GL contexts, llvmpipe threads, the UV
        cache, zlib) is in the start-up RSS."""
        with connect(self.sock, "hostile-warm-up", 60) as c:
            for f in (render_frame(640, 480), render_frame(256, 256, fmt=1), render_frame(64, 64, mode=5),
                      render_frame(320, 240, delivery=1), get_uvs_frame()):
                m = c.call(f, 60)
                m.close_fd()
            c.ping(1)
        time.sleep(0.3)
        self.startup = Snapshot.of(self.pid)

    def snapshot(self) -> Snapshot:
        return Snapshot.of(self.pid)

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def log_tail(self, n: int = 1500) -> str:
        try:
            with open(self.log_path, errors="replace") as f:
                return f.read()[-n:]
        except OSError:
            return ""

    def terminate(self, timeout: float = 15.0) -> Tuple[Optional[int], float]:
        """SIGTERM; (exit status or None if it had to be killed, seconds to exit)."""
        if not self.alive():
            return (self.proc.returncode if self.proc else None), 0.0
        t0 = time.monotonic()
        self.proc.send_signal(signal.SIGTERM)
        try:
            rc = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            return None, time.monotonic() - t0
        self.exit_seconds = time.monotonic() - t0
        return rc, self.exit_seconds

    def kill(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def close(self) -> None:
        self.terminate()
        try:
            self.log.close()
        except Exception:  # noqa: BLE001
            pass
        self.tmp.cleanup()


# ---- the good client --------------------------------------------------------------------------------

_REC = struct.Struct("<4sidd")   # kind b"PONG" / b"ERR_" / b"CONN", code, t_sent, t_answered (monotonic)


def _become(uid: int) -> None:
    """In a forked child: drop every supplementary group, then gid and uid (root only)."""
    if os.geteuid() == 0:
        os.setgroups([])
        os.setgid(uid)
        os.setuid(uid)


def _close_fds_except(keep: Sequence[int]) -> None:
    for name in os.listdir("/proc/self/fd"):
        fd = int(name)
        if fd > 2 and fd not in keep:
            try:
                os.close(fd)
            except OSError:
                pass


def fork_as(uid: int, child: Callable[[], None], keep: Sequence[int]) -> int:
    """fork(); the child closes every fd but 0-2 and `keep`, becomes `uid` (when we are root), runs
    `child` and _exits. Everything it needs is already imported: nothing is read from disk as `uid`."""
    pid = os.fork()
    if pid == 0:
        status = 0
        try:
            _close_fds_except(keep)
            _become(uid)
            child()
        except BaseException:  # noqa: BLE001 - a child never returns into the caller's stack
            traceback.print_exc()
            status = 1
        finally:
            os._exit(status)
    return pid


class GoodClient:
    """A well-behaved client in its own (forked) process, under uid GOOD_UID when run as root: one
    connection, a ping every `interval_ms`, one record per answer piped back (CLOCK_MONOTONIC is
    system-wide, so its times compare with ours). It stops when we close its control pipe."""

    def __init__(self, sock: str, interval_ms: int = 10, uid: int = GOOD_UID, name: str = "good"):
        self.sock = sock
        self.uid = uid if os.geteuid() == 0 else os.geteuid()
        self.records: List[Tuple[bytes, int, float, float]] = []
        self._lock = threading.Lock()
        self._arrived = threading.Condition(self._lock)
        stop_r, stop_w = os.pipe()
        data_r, data_w = os.pipe()
        self.pid = fork_as(self.uid, lambda: good_client_loop(sock, interval_ms, name, stop_r, data_w),
                           keep=(stop_r, data_w))
        os.close(stop_r)
        os.close(data_w)
        self._stop_w = stop_w
        self._data = os.fdopen(data_r, "rb", buffering=0)
        self.returncode: Optional[int] = None
        self._reader = threading.Thread(target=self._read, daemon=True, name="good-client-reader")
        self._reader.start()
        deadline = time.monotonic() + 20
        with self._lock:
            while not any(r[0] == b"PONG" for r in self.records):
                if not self.alive() or time.monotonic() > deadline:
                    self.stop()
                    raise StartError(f"the good client got no pong (records: {self.records[:3]})")
                self._arrived.wait(0.1)

    def alive(self) -> bool:
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid == self.pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode is None

    def _read(self) -> None:
        buf = b""
        while True:
            data = self._data.read(_REC.size * 64)
            if not data:
                return
            buf += data
            with self._lock:
                while len(buf) >= _REC.size:
                    self.records.append(_REC.unpack(buf[:_REC.size]))
                    buf = buf[_REC.size:]
                self._arrived.notify_all()

    def wait_past(self, t: float, timeout: float = 5.0) -> bool:
        """Until an answer to a ping sent after t arrived (so that any ping outstanding at t is in)."""
        deadline = time.monotonic() + timeout
        with self._lock:
            while not any(r[2] > t for r in self.records[-50:]):
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._arrived.wait(min(left, 0.05))
        return True

    def window(self, a: float, b: float) -> dict:
        """Ping statistics of [a, b]: every ping whose [sent, answered] overlaps it."""
        with self._lock:
            recs = [r for r in self.records if r[3] >= a and r[2] <= b]
            last_answer = max((r[3] for r in self.records), default=a)
        lat = [(r[3] - r[2]) * 1000.0 for r in recs if r[0] == b"PONG"]
        errors = [(r[0].decode(), r[1]) for r in recs if r[0] != b"PONG"]
        now = time.monotonic()
        # A ping still unanswered: it has waited at least since the last answer (minus one interval).
        stuck_ms = max(0.0, (min(now, b + 5.0) - last_answer) * 1000.0 - 20.0) if last_answer < b else 0.0
        mx = max(lat + [stuck_ms]) if lat or stuck_ms else math.nan
        return {"n": len(lat), "p50": percentile(lat, 50), "p99": percentile(lat, 99), "max": mx,
                "errors": errors, "stuck_ms": stuck_ms, "latencies": lat}

    def stop(self) -> None:
        if self._stop_w is not None:
            os.close(self._stop_w)
            self._stop_w = None
        deadline = time.monotonic() + 5
        while self.alive() and time.monotonic() < deadline:
            time.sleep(0.02)
        if self.alive():
            os.kill(self.pid, signal.SIGKILL)
            os.waitpid(self.pid, 0)
            self.returncode = -9
        self._reader.join(2)
        self._data.close()


def good_client_loop(sock: str, interval_ms: int, name: str, stop_fd: int, out_fd: int) -> None:
    """Ping every interval_ms until stop_fd reaches EOF; one _REC per answer (or failure) to out_fd."""
    interval = interval_ms / 1000.0
    conn = None
    n = 0

    def emit(kind: bytes, code_: int, t0: float, t1: float) -> None:
        os.write(out_fd, _REC.pack(kind, code_, t0, t1))

    while True:
        t0 = time.monotonic()
        if conn is None:
            try:
                conn = connect(sock, name, 30)
            except (OSError, Closed, DaemonError, TimeoutError, ec.EnvmapdError) as e:
                emit(b"CONN", getattr(e, "code", -1) or -1, t0, time.monotonic())
                conn = None
            t0 = time.monotonic()
        if conn is not None:
            try:
                n += 1
                payload = conn.ping(n, 30)
                emit(b"PONG" if payload == n else b"ERR_", 0 if payload == n else -4, t0, time.monotonic())
            except DaemonError as e:
                emit(b"ERR_", e.code or -1, t0, time.monotonic())
            except (OSError, Closed, TimeoutError, ec.EnvmapdError) as e:
                emit(b"ERR_", -2 if isinstance(e, TimeoutError) else -3, t0, time.monotonic())
                conn.close()
                conn = None
        # Sleep the rest of the interval, or stop when the parent closes the control pipe.
        wait = max(0.0, interval - (time.monotonic() - t0)) if conn is not None else 0.1
        r, _, _ = select.select([stop_fd], [], [], wait)
        if r and not os.read(stop_fd, 4096):
            if conn is not None:
                conn.close()
            return


def run_oneshot(sock: str, action: str, uid: int = GOOD_UID, timeout: float = 20.0) -> dict:
    """`action` ("hello-ping" | "upload-mesh") in a forked process under `uid`: {"ok": bool, ...}."""
    r, w = os.pipe()
    pid = fork_as(uid, lambda: os.write(w, json.dumps(oneshot(sock, action)).encode()), keep=(w,))
    os.close(w)
    out = b""
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([r], [], [], max(0.0, deadline - time.monotonic()))
            if not ready:
                break
            data = os.read(r, 65536)
            if not data:
                break
            out += data
    finally:
        os.close(r)
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        os.waitpid(pid, 0)
    try:
        return json.loads(out)
    except ValueError:
        return {"ok": False, "why": f"no answer from the oneshot child in {timeout} s"}


def oneshot(sock: str, action: str) -> dict:
    t0 = time.monotonic()
    try:
        with connect(sock, "oneshot", 15) as c:
            if action == "hello-ping":
                c.ping(7)
                res = {"ok": True}
            elif action == "upload-mesh":
                m = c.expect(small_mesh_frame, T_MESH_UPLOADED)
                index, gen = mesh_id(m)
                c.expect(lambda rid: ec.encode_release_mesh(rid, index, gen), T_ACK)
                res = {"ok": True, "mesh": [index, gen]}
            else:
                res = {"ok": False, "why": "unknown action"}
    except DaemonError as e:
        res = {"ok": False, "code": e.code, "why": str(e)}
    except (OSError, Closed, TimeoutError, ec.EnvmapdError) as e:
        res = {"ok": False, "why": f"{type(e).__name__}: {e}"}
    res["seconds"] = round(time.monotonic() - t0, 3)
    res["uid"] = os.getuid()
    return res


# ---- one attack, measured ---------------------------------------------------------------------------


@dataclasses.dataclass
class AttackResult:
    name: str
    ping: dict
    before: Snapshot
    after: Snapshot
    peak_rss: int
    peak_rss_shmem: int
    peak_fds: int
    peak_shmem: int
    seconds: float
    notes: dict
    startup_rss: int
    budget: int
    problems: List[str] = dataclasses.field(default_factory=list)

    def row(self) -> List[str]:
        p = self.ping
        f = lambda v: "nan" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.1f}"  # noqa: E731
        return [self.name, f(p["p50"]), f(p["p99"]), f(p["max"]), str(p["n"]),
                f"{self.before.rss / MiB:.0f}/{self.peak_rss / MiB:.0f}/{self.after.rss / MiB:.0f}",
                f"{self.peak_rss_shmem / MiB:.0f} / {(self.peak_shmem - self.before.shmem) / MiB:+.0f}",
                f"{self.before.fds}/{self.peak_fds}/{self.after.fds}", f"{self.seconds:.1f}",
                _fmt_notes(self.notes)]


TABLE_HEAD = ["attack", "p50 ms", "p99 ms", "max ms", "pings", "RSS before/peak/after MiB",
              "RssShmem peak / system Shmem Δ MiB",
              "fds before/peak/after", "s", "outcome"]


def _fmt_notes(notes: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in notes.items() if not k.startswith("_"))


def markdown_table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" if i == 0 or i == len(head) - 1 else "---:"
                                                          for i in range(len(head))) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def wait_quiet(pid: int, timeout: float = 20.0, window: float = 0.2, max_share: float = 0.15) -> bool:
    """Until the daemon uses under `max_share` of a core over `window` s (leftover work of an earlier
    attack would otherwise be blamed on this one); False when it stays busy for `timeout` s."""
    deadline = time.monotonic() + timeout
    while True:
        c0 = cpu_seconds(pid)
        time.sleep(window)
        if cpu_seconds(pid) - c0 <= max_share * window or not os.path.exists(f"/proc/{pid}"):
            return True
        if time.monotonic() > deadline:
            return False


def measure(daemon: Daemon, good: Optional[GoodClient], name: str, attack: Callable[[], Optional[dict]],
            settle: float = SETTLE_S, fd_baseline: Optional[int] = None) -> AttackResult:
    """Runs `attack` (which must close everything it opened) while sampling; then waits up to `settle`
    seconds for the fd count to return and RSS to come down, and checks the bounds (problems)."""
    quiet = wait_quiet(daemon.pid)
    if good is not None:
        good.wait_past(time.monotonic(), 5)
    before = daemon.snapshot()
    startup_rss = daemon.startup.rss if daemon.startup else before.rss
    a = time.monotonic()
    notes: dict = {}
    with Sampler(daemon.pid) as s:
        try:
            notes = attack() or {}
        except (Closed, TimeoutError, DaemonError, OSError, ec.EnvmapdError) as e:
            # What the daemon did to the attacker (closed on it, never answered): a result, not a crash.
            notes = {"raised": type(e).__name__, "_fail": [f"the attack's connection: {type(e).__name__}: {e}"]}
        finally:
            time.sleep(max(0.0, a + MIN_WINDOW_S - time.monotonic()))   # some pings in even the shortest window
            b = time.monotonic()
            s.stop()
    if good is not None:
        good.wait_past(b, 5)
        ping = good.window(a, b)
    else:
        ping = {"n": 0, "p50": math.nan, "p99": math.nan, "max": math.nan, "errors": [], "stuck_ms": 0.0,
                "latencies": []}
    want_fds = before.fds if fd_baseline is None else fd_baseline
    want_rss = before.rss + AFTER_MARGIN
    deadline = time.monotonic() + settle
    while True:
        after = daemon.snapshot() if daemon.alive() else before
        if (after.fds <= want_fds and after.rss <= want_rss) or time.monotonic() > deadline:
            break
        time.sleep(0.05)
    if not quiet:
        notes["_busy_before"] = True
        notes.setdefault("_fail", []).append("the daemon was still busy (CPU) from earlier work when this began")
    r = AttackResult(name, ping, before, after, s.peak_rss, s.peak("rss_shmem"), s.peak("fds"), s.peak("shmem"),
                     b - a, notes, startup_rss, daemon.budget)
    # The bounds every attack is held to.
    if not daemon.alive():
        r.problems.append(f"the daemon died (exit {daemon.proc.returncode}): {daemon.log_tail(600)}")
    if good is not None:
        if ping["errors"]:
            r.problems.append(f"good client errors: {ping['errors'][:5]}")
        if not ping["n"]:
            r.problems.append("good client: no ping answered during the attack")
        if ping["max"] > PING_LIMIT_S * 1000.0:
            r.problems.append(f"good client: a ping waited {ping['max']:.0f} ms (> {PING_LIMIT_S * 1000:.0f})")
    rss_cap = daemon.budget + startup_rss + PEAK_MARGIN
    if r.peak_rss > rss_cap:
        r.problems.append(f"peak RSS {r.peak_rss / MiB:.0f} MiB > budget {daemon.budget / MiB:.0f} + start-up "
                          f"{startup_rss / MiB:.0f} + margin {PEAK_MARGIN / MiB:.0f} MiB")
    if after.fds > want_fds:
        r.problems.append(f"fd count {after.fds} did not return to {want_fds} within {settle:.0f} s")
    if after.rss > want_rss:
        r.problems.append(f"RSS after {after.rss / MiB:.0f} MiB > before {before.rss / MiB:.0f} + "
                          f"{AFTER_MARGIN / MiB:.0f} MiB (not given back within {settle:.0f} s)")
    return r


# ---- the attacks (each returns notes; "_fail" lists contract breaches beyond the common bounds) ------------


def _outcome(m: Optional[Msg]) -> str:
    if m is None:
        return "none"
    return code_name(m.code) if m.is_error else {T_FRAME: "frame", T_MESH_UPLOADED: "mesh_uploaded", T_ACK: "ack",
                                                   T_UV_BUFFER: "uv_buffer", T_PONG: "pong"}.get(m.msg_type,
                                                                                                 hex(m.msg_type))


def v1_budget_codes() -> set:
    """What a v1 connection may get for a request that does not fit: busy (over_budget is v2 only) or
    limit_exceeded."""
    return {code("busy"), code("limit_exceeded")}


def wrong_answer(m: Optional[Msg], ok_type: int, allowed_codes: set, what: str) -> Optional[str]:
    """None when `m` is what a request promises: the reply of `ok_type`, or an error whose code is one of
    `allowed_codes` (a budget refusal); else what is wrong, for the attack's "_fail" list. Anything else,
    an error of another kind or a reply of another type included, is a failure: a check that accepted
    "not an unexpected error" would pass a daemon that answers every request with the wrong thing."""
    if m is None:
        return f"{what}: no answer"
    if m.msg_type == ok_type or (m.is_error and m.code in allowed_codes):
        return None
    want = _outcome_of_type(ok_type)
    return f"{what}: {m.describe()} (expected {want} or one of {sorted(code_name(c) for c in allowed_codes)})"


def _outcome_of_type(t: int) -> str:
    return {T_FRAME: "frame", T_MESH_UPLOADED: "mesh_uploaded", T_ACK: "ack", T_UV_BUFFER: "uv_buffer",
            T_PONG: "pong"}.get(t, hex(t))


# CI runs as root (scripts/dev test sets ENVMAP_CI=1): there a check that needs another uid must run.
REQUIRE_ROOT = os.environ.get("ENVMAP_CI") == "1"


def other_uid_oneshot(sock: str, action: str) -> dict:
    """run_oneshot under GOOD_UID when root; otherwise {"ok": False} under ENVMAP_CI=1 (the check did
    not run, and CI must say so) or {"ok": True, "skipped": True} on a developer's machine."""
    if os.geteuid() == 0:
        return run_oneshot(sock, action)
    if REQUIRE_ROOT:
        return {"ok": False, "error": "not root, so no client of another uid (ENVMAP_CI=1 runs as root)"}
    return {"ok": True, "skipped": True}


def attack_raytrace(d: Daemon, size: int = 4096, wait_s: float = 90.0) -> dict:
    with connect(d.sock, "raytrace") as c:
        t0 = time.monotonic()
        m = c.call(render_frame(size, size, mode=5), wait_s)
        m.close_fd()
        fails = []
        wrong = wrong_answer(m, T_FRAME, v1_budget_codes(), f"raytrace {size}²")
        if wrong:
            fails.append(wrong)
        c.ping(2)
        return {"result": _outcome(m), "render_s": f"{time.monotonic() - t0:.1f}", "_fail": fails}


def attack_big_upload(d: Daemon, nbytes: int = 192 * MiB) -> dict:
    mesh = mesh_of_size(nbytes)
    with connect(d.sock, "big-upload", 60) as c:
        m = upload_mesh(c, mesh, timeout=60)
        fails = []
        wrong = wrong_answer(m, T_MESH_UPLOADED, v1_budget_codes(), f"upload of {mesh.body_length / MiB:.0f} MiB")
        if wrong:
            fails.append(wrong)
        if m.msg_type == T_MESH_UPLOADED:
            c.expect(lambda rid: ec.encode_release_mesh(rid, *mesh_id(m)), T_ACK)
        c.ping(3)
        return {"MiB": f"{mesh.body_length / MiB:.0f}", "result": _outcome(m), "_fail": fails}


def attack_mesh_render_uvs(d: Daemon, nbytes: int = 12 * MiB) -> dict:
    """A mesh that fits every limit uploaded, selected, rendered and get_uvs'd: each must succeed (a
    daemon that refuses it all with busy proves nothing here); timed_out is the one refusal accepted.
    The default 12 MiB (0.5 M triangles) is what the test daemon's 256 MiB budget takes: measured, a
    24 MiB mesh's scene left 96 MiB free, and its 640×480 render wanted 115 MiB, its get_uvs 154 MiB
    (busy); a 2.6 M-triangle scene wanted 308 MiB."""
    mesh = mesh_of_size(nbytes)
    allowed = {code("timed_out")}
    fails: List[str] = []
    notes = {"MiB": f"{mesh.body_length / MiB:.0f}", "triangles": mesh.index_count // 3}
    with connect(d.sock, "mesh-render-uvs", 120) as c:
        m = upload_mesh(c, mesh, timeout=60)
        notes["upload"] = _outcome(m)
        if m.msg_type == T_MESH_UPLOADED:
            index, gen = mesh_id(m)
            s = c.call(select_mesh(index, gen), 60)
            notes["select"] = _outcome(s)
            if s.msg_type != T_ACK:
                fails.append(f"select_scene of the uploaded mesh: {s.describe()} (expected ack)")
            else:
                t0 = time.monotonic()
                r = c.call(render_frame(640, 480, mode=1), 120)
                r.close_fd()
                notes["render"] = f"{_outcome(r)} {time.monotonic() - t0:.1f}s"
                wrong = wrong_answer(r, T_FRAME, allowed, "atlas-proj render")
                if wrong:
                    fails.append(wrong)
                t0 = time.monotonic()
                u = c.call(get_uvs_frame(face_size=512), 120)
                notes["get_uvs"] = f"{_outcome(u)} {len(u.body) / MiB:.0f}MiB {time.monotonic() - t0:.1f}s"
                wrong = wrong_answer(u, T_UV_BUFFER, allowed, "get_uvs")
                if wrong:
                    fails.append(wrong)
                del u
            c.call(select_default_sphere, 60)
            c.call(lambda rid: ec.encode_release_mesh(rid, index, gen), 60)
        else:
            fails.append(f"upload of {mesh.body_length / MiB:.0f} MiB: {m.describe()} (expected mesh_uploaded)")
        c.ping(4)
    notes["_fail"] = fails
    return notes


def attack_no_hello(d: Daemon, count: int = 64) -> dict:
    hello_s = d.ms("--hello-timeout-ms")
    conns = []
    t0 = time.monotonic()
    try:
        for _ in range(count):
            conns.append(Conn(d.sock, 10))
        res = wait_all_closed(conns, hello_s + 3.0)
    finally:
        for c in conns:
            c.close()
    codes = collections.Counter()
    fails = []
    late = 0
    for i, (frames, how, when) in res.items():
        errs = [f for f in frames if f.is_error and f.request_id == 0]
        codes[code_name(errs[0].code) if errs else ("no-error-" + how)] += 1
        if how == "timeout":
            late += 1
        elif not errs:
            fails.append(f"socket {i}: closed ({how}) without an error frame")
        elif errs[0].code == code("hello_required") and when - t0 > hello_s + 1.5:
            fails.append(f"socket {i}: closed {when - t0:.1f} s after connecting (hello timeout {hello_s:.1f} s)")
    if late:
        fails.append(f"{late} of {count} sockets still open {hello_s + 3.0:.1f} s after connecting")
    if codes[code_name(code("hello_required"))] == 0:
        fails.append("no socket got hello_required")
    return {"codes": dict(codes), "_fail": fails}


def attack_flood(d: Daemon, count: int = 500) -> dict:
    per_peer = d.int_setting("--max-connections-per-peer")
    conns: List[Conn] = []
    connect_failures = collections.Counter()
    fails = []
    notes: dict = {}
    try:
        for _ in range(count):
            try:
                conns.append(Conn(d.sock, 5))
            except OSError as e:
                connect_failures[errno.errorcode.get(e.errno, str(e))] += 1
        # While they are all open: another uid still gets in.
        other = other_uid_oneshot(d.sock, "hello-ping")
        notes["other_uid"] = ("not run (not root)" if other.get("skipped") else "ok") if other.get("ok") else other
        if not other.get("ok"):
            fails.append(f"a client of another uid could not hello during the flood: {other}")
        res = wait_all_closed(conns, d.ms("--hello-timeout-ms") + 4.0)
    finally:
        for c in conns:
            c.close()
    codes = collections.Counter()
    for i, (frames, how, when) in res.items():
        errs = [f for f in frames if f.is_error and f.request_id == 0]
        codes[code_name(errs[0].code) if errs else "bare-" + how] += 1
    bare = sum(v for k, v in codes.items() if k.startswith("bare-"))
    if bare:
        fails.append(f"{bare} connections ended without an error frame: {dict(codes)}")
    if connect_failures:
        fails.append(f"connect() failed: {dict(connect_failures)}")
    admitted = codes.get(code_name(code("hello_required")), 0)
    if admitted > per_peer:
        fails.append(f"{admitted} connections of one uid admitted (max-connections-per-peer {per_peer})")
    if codes.get("busy", 0) < count - per_peer - 1:
        fails.append(f"only {codes.get('busy', 0)} busy errors for {count} connections")
    notes.update({"codes": dict(codes), "_fail": fails})
    return notes


def _stats(d: Daemon) -> dict:
    with connect(d.sock, "stats", 10) as s:
        return s.stats()


def _wait_rendered(stats_conn: Conn, before: int, timeout: float) -> int:
    """Polls get_stats until frames_rendered + frames_superseded passes `before`; returns the new value."""
    deadline = time.monotonic() + timeout
    while True:
        st = stats_conn.stats()
        v = st["frames_rendered"] + st["frames_superseded"]
        if v > before or time.monotonic() > deadline:
            return v
        time.sleep(0.02)


def attack_memfd_never_read(d: Daemon, size: int = 2048, requests: int = 12, fmt: int = 0,
                            delivery: int = 1, name: str = "memfd", solo: bool = True) -> dict:
    """Render requests paced one per finished render (or per 1.5 s when none finishes), never read; then
    everything is drained and every request must have had its one answer. `solo`: no other client
    renders meanwhile, so the daemon-wide frames_rendered counts this connection's frames alone and
    the bound on frames rendered while none was read can be checked (the soak runs a good renderer
    beside it, so it passes solo=False; the test suite checks that bound)."""
    max_frames = d.int_setting("--max-memfd-frames")
    frame_bytes = size * size * 4
    fails: List[str] = []
    shmem0 = meminfo_shmem()
    peak_shmem = shmem0
    with connect(d.sock, "stats", 30) as st, connect(d.sock, name, 60) as c:
        s0 = st.stats()
        done = s0["frames_rendered"] + s0["frames_superseded"]
        pace = 3.0
        rids = []
        for i in range(requests):
            rid = c.rid()
            rids.append(rid)
            eye = (0.6 + 0.001 * i, 1.2, 3.2)
            c.send(render_frame(size, size, mode=1, fmt=fmt, delivery=delivery, eye=eye)(rid))
            now_done = _wait_rendered(st, done, pace)
            if now_done == done:
                pace = 0.2   # the daemon holds the renders back: no need to wait for each any more
            done = now_done
            peak_shmem = max(peak_shmem, meminfo_shmem())
        time.sleep(1.0)
        peak_shmem = max(peak_shmem, meminfo_shmem())
        s1 = st.stats()
        rendered_unread = s1["frames_rendered"] - s0["frames_rendered"]
        # Now read: the waiting renders go on; every request gets one answer.
        answers = collections.Counter()
        closed = None
        got: Dict[int, str] = {}   # request id -> its answer's outcome
        repeated = 0
        pings = set()
        deadline = time.monotonic() + 45
        while len(got) < len(rids) and time.monotonic() < deadline:
            try:
                m = c.read_msg(1.0)
            except Closed as e:
                closed = e.how
                break
            except TimeoutError:
                # Nothing for a second: a ping, in case the daemon only looks at what we have read when
                # the connection does something (a client that reads may also send).
                try:
                    rid = c.rid()
                    pings.add(rid)
                    c.send(ec.encode_ping(rid, rid))
                except OSError as e:
                    closed = f"send: {e}"
                    break
                continue
            m.close_fd()
            if m.request_id in pings:
                continue
            if m.request_id in got:
                repeated += 1
            got[m.request_id] = _outcome(m)
            answers[_outcome(m)] += 1
        if closed is None and len(got) < len(rids):
            fails.append(f"only {len(got)} of {len(rids)} renders answered after reading resumed")
        # What each answer is, not only that there is one: a render that waited is rendered (a frame)
        # or replaced by a newer one (superseded, SPEC.md §5.6); the newest is never replaced, so it is
        # a frame unless the client was disconnected for not reading.
        wrong = {k: v for k, v in answers.items() if k not in ("frame", "superseded")}
        if wrong:
            fails.append(f"renders answered other than frame or superseded: {wrong}")
        if repeated:
            fails.append(f"{repeated} renders answered more than once")
        if closed is None and got.get(rids[-1]) != "frame":
            fails.append(f"the newest render's answer: {got.get(rids[-1], 'none')} (expected a frame)")
    delta = peak_shmem - shmem0
    notes = {"rendered_unread": rendered_unread, "answers": dict(answers), "closed": closed or "no",
             "shmem_delta_MiB": f"{delta / MiB:.0f}"}
    if delivery == 1:
        cap = max_frames * frame_bytes + SHMEM_MARGIN
        if delta > cap:
            fails.append(f"Shmem grew by {delta / MiB:.0f} MiB > max-memfd-frames {max_frames} × "
                         f"{frame_bytes / MiB:.0f} MiB + {SHMEM_MARGIN / MiB:.0f} MiB")
        if solo and rendered_unread > max_frames + 1:
            fails.append(f"{rendered_unread} memfd frames rendered while none was read (max-memfd-frames "
                         f"{max_frames})")
        if closed:
            fails.append(f"the memfd client was disconnected ({closed})")
    notes["_fail"] = fails
    return notes


def attack_announced_body(d: Daemon, msg_type_: int, expect_code: int, body: int = 512 * MiB - 24) -> dict:
    body -= body % 8
    fails: List[str] = []
    with connect(d.sock, "announce", 30) as c:
        rss0 = _status_kib(d.pid, "VmRSS")
        rid = c.rid()
        c.send(header(msg_type_, rid, body))
        t0 = time.monotonic()
        try:
            m = c.wait(rid, 2.0)
            early = f"{(m.t - t0) * 1000:.0f}ms"
        except TimeoutError:
            m, early = None, "none"
            fails.append("no error within 2 s of the header (before any body byte)")
        if m is not None and (not m.is_error or m.code != expect_code):
            fails.append(f"expected {code_name(expect_code)} right after the header, got {m.describe()}")
        zero = bytes(4 * MiB)
        peak = rss0
        sent = 0
        t1 = time.monotonic()
        try:
            while sent < body:
                n = min(len(zero), body - sent)
                c.send(memoryview(zero)[:n])
                sent += n
                if sent % (64 * MiB) < len(zero):
                    peak = max(peak, _status_kib(d.pid, "VmRSS"))
        except OSError as e:
            fails.append(f"the daemon stopped reading the body after {sent / MiB:.0f} MiB ({e})")
        send_s = time.monotonic() - t1
        if m is None:
            try:
                m = c.wait(rid, 10)
            except (TimeoutError, Closed) as e:
                fails.append(f"no answer at all: {e}")
        try:
            c.ping(99, 10)
            usable = "yes"
        except (Closed, TimeoutError, DaemonError, OSError) as e:
            usable = f"no ({e})"
            fails.append(f"connection not usable after the discarded body: {e}")
        peak = max(peak, _status_kib(d.pid, "VmRSS"))
    if peak - rss0 > BODY_RSS_MARGIN:
        fails.append(f"RSS grew by {(peak - rss0) / MiB:.0f} MiB while the refused body streamed in")
    return {"answer": _outcome(m), "after_header": early, "body_MiB": body // MiB, "send_s": f"{send_s:.1f}",
            "rss_growth_MiB": f"{(peak - rss0) / MiB:.0f}", "usable": usable, "_fail": fails}


def attack_png_faces(d: Daemon, size: int = 4096) -> dict:
    fails = []
    with connect(d.sock, "png-faces", 120) as c:
        t0 = time.monotonic()
        m = c.call(six_face_frame(size), 120)
        wrong = wrong_answer(m, T_ACK, v1_budget_codes(), f"six {size}² PNG faces")
        if wrong:
            fails.append(wrong)
        c.ping(5)
        return {"wire_KiB": 6 * len(black_png(size)) // KiB, "decoded_MiB": 6 * size * size * 4 // MiB,
                "result": _outcome(m), "s": f"{time.monotonic() - t0:.1f}", "_fail": fails}


def attack_slowloris(d: Daemon, pre_hello: int = 8, interval: float = 0.1) -> dict:
    """`pre_hello` connections trickle a hello one byte every `interval` (the hello timeout must end them
    with hello_required); one more, after a real hello, trickles a ping the same way (it must get its
    pong: slow is not hostile once the hello is done, unless an idle timeout is set)."""
    hello_s = d.ms("--hello-timeout-ms")
    fails = []
    pre = [Conn(d.sock, 10) for _ in range(pre_hello)]
    post = connect(d.sock, "slowloris-post", 30)
    hello_bytes = ec.encode_hello(1, "slowloris")
    ping_rid = post.rid()
    ping_bytes = ec.encode_ping(ping_rid, 0x5105)
    ended: Dict[int, Tuple[float, Optional[Msg], str]] = {}
    t0 = time.monotonic()
    pong = None
    try:
        for i in range(max(len(hello_bytes), len(ping_bytes))):
            if i >= len(ping_bytes) and len(ended) == len(pre):
                break   # the ping is sent whole and every pre-hello trickler is gone
            for k, c in enumerate(pre):
                if k in ended or i >= len(hello_bytes):
                    continue
                try:
                    c.send(hello_bytes[i:i + 1])
                except OSError:
                    pass
            if i < len(ping_bytes):
                post.send(ping_bytes[i:i + 1])
            for k, c in enumerate(pre):   # who has been answered and closed by now
                if k in ended:
                    continue
                c.sock.setblocking(False)
                try:
                    while True:
                        data = c.sock.recv(65536)
                        if not data:
                            ended[k] = (time.monotonic(), _first_msg(c.buf), "eof")
                            break
                        c.buf += data
                except (BlockingIOError, InterruptedError):
                    pass
                except ConnectionResetError:
                    ended[k] = (time.monotonic(), _first_msg(c.buf), "reset")
                finally:
                    c.sock.setblocking(True)
            time.sleep(interval)
        try:
            pong = post.wait(ping_rid, 5)
        except (TimeoutError, Closed) as e:
            fails.append(f"the post-hello slowloris got no pong: {e}")
    finally:
        for c in pre:
            c.close()
        post.close()
    for k in range(pre_hello):
        if k not in ended:
            fails.append(f"pre-hello slowloris {k} still open after {time.monotonic() - t0:.1f} s")
            continue
        when, m, how = ended[k]
        if m is None or not m.is_error:
            fails.append(f"pre-hello slowloris {k}: closed ({how}) without an error frame")
        elif when - t0 > hello_s + 1.0 + interval:
            fails.append(f"pre-hello slowloris {k}: closed after {when - t0:.1f} s (hello timeout {hello_s:.1f} s)")
    codes = collections.Counter(code_name(v[1].code) if v[1] is not None else "none" for v in ended.values())
    return {"pre_hello": dict(codes), "post_hello_ping": _outcome(pong), "_fail": fails}


def _first_msg(buf: bytearray) -> Optional[Msg]:
    if len(buf) < ec.HEADER_SIZE:
        return None
    _m, _v, mt, fl, bl, rid = ec.HEADER.unpack_from(buf, 0)
    return Msg(mt, fl, rid, bytes(buf[ec.HEADER_SIZE:ec.HEADER_SIZE + bl]))


def attack_uvs_flood(d: Daemon, count: int = 300, face_size: int = 512) -> dict:
    """`count` get_uvs pipelined, each from a different eye (no cache hit), read on a thread."""
    fails = []
    answers = collections.Counter()
    with connect(d.sock, "uvs-flood", 60) as c:
        done = threading.Event()
        got = []

        def reader():
            try:
                while len(got) < count:
                    m = c.read_msg(60)
                    got.append(m.request_id)
                    answers[_outcome(m)] += 1
            except (TimeoutError, Closed, OSError) as e:
                answers[f"stopped:{type(e).__name__}"] += 1
            done.set()

        t = threading.Thread(target=reader, daemon=True)
        t.start()
        t0 = time.monotonic()
        for i in range(count):
            a = 2 * math.pi * i / count
            c.send(get_uvs_frame(eye=(3.2 * math.sin(a), 1.2, 3.2 * math.cos(a)), face_size=face_size)(c.rid()))
        done.wait(90)
        t.join(1)
        secs = time.monotonic() - t0
    ok = answers.get("uv_buffer", 0)
    bad = {k: v for k, v in answers.items() if k not in ("uv_buffer", "busy", "superseded")}
    if bad:
        fails.append(f"unexpected answers: {bad}")
    if sum(answers.values()) < count:
        fails.append(f"{sum(answers.values())} of {count} get_uvs answered")
    return {"answers": dict(answers), "uv_buffers_per_s": f"{ok / secs:.0f}", "_fail": fails}


def attack_disconnect_mid_upload(d: Daemon, nbytes: int = 64 * MiB, times: int = 4) -> dict:
    """`times` uploads cut off half way (the connection closed); then the same upload, whole, must
    succeed: a half-received body's memory (and budget) is given back."""
    mesh = mesh_of_size(nbytes)
    fails = []
    lives0 = _stats(d)["meshes_live"]

    def whole() -> Msg:
        with connect(d.sock, "whole-upload", 60) as c:
            m = upload_mesh(c, mesh, timeout=60)
            if m.msg_type == T_MESH_UPLOADED:
                c.expect(lambda rid: ec.encode_release_mesh(rid, *mesh_id(m)), T_ACK)
            return m

    control = whole()   # the same upload on a daemon that has seen no cut one
    if control.msg_type != T_MESH_UPLOADED:   # else the check below compares two refusals
        fails.append(f"a whole {mesh.body_length / MiB:.0f} MiB upload on a daemon that has seen no cut one: "
                     f"{control.describe()} (expected mesh_uploaded)")
    for _ in range(times):
        with Conn(d.sock, 30) as c:
            c.hello("cut-upload")
            upload_mesh(c, mesh, stop_after=mesh.body_length // 2)
    time.sleep(0.3)
    m = whole()
    if control.msg_type == T_MESH_UPLOADED and m.msg_type != T_MESH_UPLOADED:
        fails.append(f"a whole {mesh.body_length / MiB:.0f} MiB upload, accepted before {times} cut ones, "
                     f"is refused after them: {m.describe()}")
    lives1 = _stats(d)["meshes_live"]
    if lives1 != lives0:
        fails.append(f"meshes_live {lives0} -> {lives1}")
    return {"MiB": f"{mesh.body_length / MiB:.0f}", "cut": times, "before": _outcome(control), "after": _outcome(m),
            "_fail": fails}


def attack_png_never_read(d: Daemon, size: int = 2048, requests: int = 6) -> dict:
    return attack_memfd_never_read(d, size=size, requests=requests, fmt=1, delivery=0, name="png-never-read")


def attack_raw_never_read(d: Daemon, size: int = 2048, requests: int = 16) -> dict:
    """Raw inline frames (16 MiB each at 2048²) requested and never read: unsent reply bytes pile up."""
    return attack_memfd_never_read(d, size=size, requests=requests, fmt=0, delivery=0, name="raw-never-read")


def attack_many_meshes(d: Daemon, uploads: int = 20) -> dict:
    """Maximum-size meshes (the daemon's max_mesh_vertices / max_mesh_indices) from one connection."""
    limits = None
    per_peer = d.int_setting("--max-meshes-per-peer")
    fails = []
    outcomes = collections.Counter()
    with connect(d.sock, "many-meshes", 60) as c:
        limits = c.hello_reply.limits
        copies = max(1, min(limits.max_mesh_vertices // TILE_VERTICES, limits.max_mesh_indices // TILE_INDICES))
        mesh = MeshUpload(copies)
        ids = []
        for _ in range(uploads):
            m = upload_mesh(c, mesh, timeout=60)
            outcomes[_outcome(m)] += 1
            if m.msg_type == T_MESH_UPLOADED:
                ids.append(mesh_id(m))
            elif m.is_error and m.code not in v1_budget_codes():
                fails.append(f"upload: {m.describe()}")
        if len(ids) != per_peer:   # the test's daemon allows the bytes of more: the count decides
            fails.append(f"{len(ids)} meshes alive for one peer after {uploads} uploads (max-meshes-per-peer "
                         f"{per_peer}: exactly that many)")
        other = other_uid_oneshot(d.sock, "upload-mesh")
        if not other.get("ok"):
            fails.append(f"another uid could not upload a mesh meanwhile: {other}")
        live_open = _stats(d)["meshes_live"]
    time.sleep(0.3)
    live_closed = _stats(d)["meshes_live"]
    if live_closed:
        fails.append(f"{live_closed} meshes still alive after their connection closed")
    return {"mesh_MiB": f"{mesh.body_length / MiB:.1f}", "outcomes": dict(outcomes), "live_open": live_open,
            "live_after_close": live_closed,
            "other_uid": ("not run (not root)" if other.get("skipped") else "ok") if other.get("ok") else "failed",
            "_fail": fails}


# The attacks of test_hostile.py's TestDefaultLimits, by the names its tables use (bench/load_bench.py
# runs these): (name, attack(daemon) -> notes).
STANDARD_ATTACKS = [
    ("raytrace 4096²", lambda d: attack_raytrace(d, 4096)),
    ("upload_mesh 192 MiB", lambda d: attack_big_upload(d, 192 * MiB)),
    ("12 MiB mesh: render + get_uvs", lambda d: attack_mesh_render_uvs(d, 12 * MiB)),
    ("64 sockets, no hello", lambda d: attack_no_hello(d, 64)),
    ("500 connections", lambda d: attack_flood(d, 500)),
    ("memfd 2048², never read", lambda d: attack_memfd_never_read(d, 2048, 12)),
    ("512 MiB body, ping", lambda d: attack_announced_body(d, T_PING, code("limit_exceeded"))),
    ("512 MiB body, unknown", lambda d: attack_announced_body(d, T_UNKNOWN, code("unknown_message_type"))),
    ("6 PNG faces → 4096²", lambda d: attack_png_faces(d, 4096)),
    ("slowloris", lambda d: attack_slowloris(d, 8, 0.1)),
    ("PNG 2048², never read", lambda d: attack_png_never_read(d, 2048, 6)),
    ("raw 2048² inline, never read", lambda d: attack_raw_never_read(d, 2048, 16)),
    ("get_uvs ×1000", lambda d: attack_uvs_flood(d, 1000, 512)),
    ("upload cut mid-body ×4", lambda d: attack_disconnect_mid_upload(d, 64 * MiB, 4)),
]


# ---- script entry ---------------------------------------------------------------------------------

if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "good-client":   # pings to stdout, until stdin closes
        good_client_loop(sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 10, "good", 0, 1)
        sys.exit(0)
    if len(sys.argv) == 4 and sys.argv[1] == "oneshot":
        print(json.dumps(oneshot(sys.argv[2], sys.argv[3])))
        sys.exit(0)
    print(__doc__, file=sys.stderr)
    sys.exit(2)
