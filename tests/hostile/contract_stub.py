#!/usr/bin/env python3
"""A stand-in for envmapd that follows the hostile-client contract, for checking the harness of
tests/hostile itself (not a daemon: no GL, black images, empty UV buffers, a raytrace that burns CPU
for w*h/1.6e6 s, a thread per connection). Every test of the suite passes against it:

    ENVMAPD_BINARY=$PWD/tests/hostile/contract_stub.py python3 -m pytest -q tests/hostile

so a test that fails against envmapd points at envmapd, not at the harness. What it does: the flags of
the contract; per-uid (SO_PEERCRED) and total connection limits with a busy error; a hello timeout
(hello_required) and an idle timeout (timed_out); bodies longer than their type allows refused right
after the header and discarded; upload_mesh / upload_environment / render reserved from one budget
(busy on v1); meshes owned by their connection; a newer render cancels the running one (superseded);
at most --max-memfd-frames memfd frames unread (SIOCOUTQ); SIGTERM cancels and exits 0."""

import array
import fcntl
import os
import signal
import socket
import struct
import sys
import threading
import time
import zlib

HDR = struct.Struct("<4sHHIIQ")
FLAGS = ["--socket", "--socket-mode", "--backend", "--memory-budget", "--hello-timeout-ms", "--idle-timeout-ms",
         "--max-clients", "--max-connections-per-peer", "--max-meshes-per-peer", "--max-memfd-frames",
         "--max-frame-bytes", "--shutdown-timeout-ms", "--max-mesh-vertices", "--max-mesh-indices"]
if "--help" in sys.argv:
    print("contract stub\n" + "\n".join("  " + f for f in FLAGS), file=sys.stderr)
    sys.exit(0)
opt = {}
a = sys.argv[1:]
for i in range(0, len(a), 2):
    opt[a[i]] = a[i + 1]


def size(t):
    t = t.upper()
    m = {"K": 10, "M": 20, "G": 30}
    return int(t[:-1]) << m[t[-1]] if t[-1] in m else int(t)


BUDGET = size(opt.get("--memory-budget", "512M"))
HELLO_S = int(opt.get("--hello-timeout-ms", 5000)) / 1000
IDLE_S = int(opt.get("--idle-timeout-ms", 0)) / 1000
MAX_CLIENTS = int(opt.get("--max-clients", 64))
PER_PEER = int(opt.get("--max-connections-per-peer", 16))
MESHES_PER_PEER = int(opt.get("--max-meshes-per-peer", 8))
MEMFD_FRAMES = int(opt.get("--max-memfd-frames", 4))
MAX_FRAME = int(opt.get("--max-frame-bytes", 512 << 20))
MAX_V = int(opt.get("--max-mesh-vertices", 1 << 23))
MAX_I = int(opt.get("--max-mesh-indices", 3 << 24))

lock = threading.Lock()
state = {"used": 0, "clients": 0, "total": 0, "frames": 0, "superseded": 0, "meshes": {}, "next_mesh": 0,
         "per_uid": {}, "conns": set(), "stopping": False, "requests": 0, "uvs": 0}


def reserve(n):
    with lock:
        if state["used"] + n > BUDGET:
            return False
        state["used"] += n
        return True


def unreserve(n):
    with lock:
        state["used"] -= n


def err_frame(rid, code, ftype=0, msg="x"):
    m = msg.encode()
    body = struct.pack("<4I", code, ftype, len(m), 0) + m + b"\0" * (-len(m) % 8)
    return HDR.pack(b"EMAP", 1, 0x80FF, 0, len(body), rid) + body


def frame(t, rid, body, flags=0):
    return HDR.pack(b"EMAP", 1, t, flags, len(body), rid) + body


MAXBODY = {0x0001: 16 + 4096, 0x0002: 96, 0x0005: 64, 0x0006: 96, 0x0007: 0, 0x0008: 8, 0x0009: 8}


class Conn:
    def __init__(self, sock, uid):
        self.s, self.uid = sock, uid
        self.wlock = threading.Lock()
        self.job = None   # (rid, cancel event)
        self.meshes = set()
        self.sent = 0
        self.memfd_ends = []
        self.closed = False

    def send(self, data, fd=None):
        with self.wlock:
            if self.closed:
                return
            try:
                if fd is not None:
                    self.s.sendmsg([data[:1]], [(socket.SOL_SOCKET, socket.SCM_RIGHTS, array.array("i", [fd]))])
                    self.s.sendall(data[1:])
                else:
                    self.s.sendall(data)
                self.sent += len(data)
                if fd is not None:
                    self.memfd_ends.append(self.sent)
            except OSError:
                pass

    def memfd_in_flight(self):
        outq = struct.unpack("i", fcntl.ioctl(self.s.fileno(), 0x5411, b"\0\0\0\0"))[0]
        read_upto = self.sent - outq
        self.memfd_ends = [e for e in self.memfd_ends if e > read_upto]
        return len(self.memfd_ends)

    def read_exact(self, n, deadline=None):
        buf = bytearray(n)   # one allocation (mmap'd when large): given back whole when dropped
        view = memoryview(buf)
        got = 0
        while got < n:
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError
                self.s.settimeout(left)
            else:
                self.s.settimeout(IDLE_S if IDLE_S else None)
            try:
                k = self.s.recv_into(view[got:], min(n - got, 1 << 20))
            except socket.timeout:
                raise TimeoutError
            if not k:
                raise EOFError
            got += k
        return buf

    def discard(self, n):
        while n:
            self.s.settimeout(None)
            d = self.s.recv(min(n, 1 << 16))
            if not d:
                raise EOFError
            n -= len(d)

    def run(self):
        try:
            self.loop()
        except (EOFError, OSError, TimeoutError):
            pass
        finally:
            self.cleanup()

    def loop(self):
        deadline = time.monotonic() + HELLO_S
        hello = False
        while True:
            try:
                h = self.read_exact(24, None if hello else deadline)
            except TimeoutError:
                self.send(err_frame(0, 33 if not hello else 47, 0, "timeout"))
                return
            magic, ver, t, fl, bl, rid = HDR.unpack(h)
            if magic != b"EMAP" or bl % 8 or 24 + bl > MAX_FRAME:
                self.send(err_frame(0, 1))
                return
            with lock:
                state["requests"] += 1
            if t not in MAXBODY and t not in (3, 4):
                self.send(err_frame(rid, 16, t))
                self.discard(bl)
                continue
            if t in MAXBODY and bl > MAXBODY[t]:
                self.send(err_frame(rid, 23, t))
                self.discard(bl)
                continue
            if t == 3:
                self.upload_mesh(rid, bl)
                continue
            body = self.read_exact(bl, None if hello else deadline)
            if t == 1:
                hello = True
                desc = b"stub"
                b = struct.pack("<8I", 1, 2, 6, 2, 2, 1, len(desc), 0) + struct.pack(
                    "<8I", MAX_FRAME, 4096, 8192, MAX_V, MAX_I, 1 << 25, 1 << 23, 3 << 24)
                b += struct.pack("<6I", 0, 1, 2, 3, 4, 5) + struct.pack("<2I", 0, 1) + struct.pack("<2I", 0, 1)
                b += struct.pack("<2I", 2, 0)[:4] + b"\0" * 4 + desc + b"\0" * 4
                self.send(frame(0x8001, rid, b))
                continue
            if not hello:
                self.send(err_frame(rid, 33, t))
                continue
            if t == 8:
                self.send(frame(0x8008, rid, body))
            elif t == 7:
                with lock:
                    v = [0, state["clients"], state["total"], state["requests"], 0, 0, state["frames"],
                         state["superseded"], state["uvs"], 0, len(state["meshes"]), 0, 0]
                self.send(frame(0x8007, rid, struct.pack("<13Q", *v)))
            elif t == 9:
                idx, gen = struct.unpack("<2I", body)
                with lock:
                    mine = (idx, gen) in self.meshes
                    if mine:
                        n = state["meshes"].pop((idx, gen))
                        self.meshes.discard((idx, gen))
                if mine:
                    unreserve(n)
                    self.send(frame(0x8000, rid, b""))
                else:
                    self.send(err_frame(rid, 35, t))
            elif t == 2:
                kind = struct.unpack_from("<I", body)[0]
                if kind == 4:
                    idx, gen = struct.unpack_from("<2I", body, 8)
                    if (idx, gen) not in self.meshes:
                        self.send(err_frame(rid, 35, t))
                        continue
                self.send(frame(0x8000, rid, b""))
            elif t == 4:
                layout, count = struct.unpack_from("<2I", body)
                need = 0
                for i in range(count):
                    f, w, hh, n = struct.unpack_from("<4I", body, 8 + 16 * i)
                    need += w * hh * 4
                if not reserve(need):
                    self.send(err_frame(rid, 42, 4))
                else:
                    unreserve(need)
                    self.send(frame(0x8000, rid, b""))
            elif t == 6:
                face, gutter = struct.unpack_from("<2I", body, 88)
                layout = struct.unpack_from("<I", body, 84)[0]
                cells = {0: (3, 2), 1: (6, 1), 2: (4, 3)}[layout]
                c = face + 2 * gutter
                b = struct.pack("<8I", 0, 0, 2, layout, face, gutter, cells[0] * c, cells[1] * c) + b"\0" * 48 + \
                    b"\0" * 48
                time.sleep(0.001)
                with lock:
                    state["uvs"] += 1
                self.send(frame(0x8006, rid, b))
            elif t == 5:
                self.render(rid, body)

    def upload_mesh(self, rid, bl):
        head = self.read_exact(8)
        nv, ni = struct.unpack("<2I", head)
        need = 2 * bl
        with lock:
            too_many = len(self.meshes) >= MESHES_PER_PEER
        if nv > MAX_V or ni > MAX_I or too_many:
            self.send(err_frame(rid, 23, 3))
            self.discard(bl - 8)
            return
        if not reserve(need):
            self.send(err_frame(rid, 42, 3))
            self.discard(bl - 8)
            return
        try:
            data = self.read_exact(bl - 8)
        except BaseException:
            unreserve(need)
            raise
        del data
        with lock:
            state["next_mesh"] += 1
            mid = (state["next_mesh"], 1)
            state["meshes"][mid] = need
            self.meshes.add(mid)
        self.send(frame(0x8003, rid, struct.pack("<2I", *mid)))

    def render(self, rid, body):
        w, hgt, mode, box, fmt, delivery = struct.unpack_from("<6I", body, 40)
        if fmt == 0 and delivery == 0 and 24 + 80 + ((w * hgt * 4 + 7) & ~7) > MAX_FRAME:
            self.send(err_frame(rid, 23, 5))
            return
        if delivery == 1 and w * hgt * 4 > MAX_FRAME:
            self.send(err_frame(rid, 23, 5))
            return
        if self.job is not None:
            self.job[1].set()
        cancel = threading.Event()
        self.job = (rid, cancel)
        threading.Thread(target=self.render_job, args=(rid, w, hgt, mode, fmt, delivery, cancel), daemon=True).start()

    def render_job(self, rid, w, hgt, mode, fmt, delivery, cancel):
        need = w * hgt * 8
        if not reserve(need):
            self.send(err_frame(rid, 42, 5))
            return
        try:
            secs = w * hgt / (1.6e6 if mode == 5 else 4e7)
            end = time.monotonic() + secs
            while time.monotonic() < end:
                if cancel.is_set() or state["stopping"]:
                    with lock:
                        state["superseded"] += 1
                    self.send(err_frame(rid, 44 if state["stopping"] else 43, 5))
                    return
                x = 0
                for i in range(20000):
                    x += i
            if fmt == 1:
                raw = b"".join(b"\0" + bytes(4 * w) for _ in range(hgt))
                ihdr = struct.pack(">IIBBBBB", w, hgt, 8, 6, 0, 0, 0)

                def ch(k, d):
                    return struct.pack(">I", len(d)) + k + d + struct.pack(">I", zlib.crc32(k + d))
                img = b"\x89PNG\r\n\x1a\n" + ch(b"IHDR", ihdr) + ch(b"IDAT", zlib.compress(raw, 1)) + ch(b"IEND", b"")
            else:
                img = None
            n = w * hgt * 4 if fmt == 0 else len(img)
            if delivery == 0 and 24 + 80 + n + (-n % 8) > MAX_FRAME:
                self.send(err_frame(rid, 23, 5, "reply larger than max_frame_bytes"))
                return
            if delivery == 1:
                while self.memfd_in_flight() >= MEMFD_FRAMES:
                    if cancel.is_set() or self.closed or state["stopping"]:
                        self.send(err_frame(rid, 43, 5))
                        return
                    time.sleep(0.02)
            with lock:
                state["frames"] += 1
                seq = state["frames"]
            fixed = struct.pack("<6I7Q", w, hgt, mode, fmt, delivery, 0, n, seq, 0, 0, 0, 0, 0)
            if delivery == 1:
                fd = os.memfd_create("frame", os.MFD_CLOEXEC | os.MFD_ALLOW_SEALING)
                os.write(fd, img if img is not None else bytes(n))   # real pages: they count in Shmem
                fcntl.fcntl(fd, fcntl.F_ADD_SEALS, fcntl.F_SEAL_SHRINK | fcntl.F_SEAL_GROW | fcntl.F_SEAL_WRITE |
                            fcntl.F_SEAL_SEAL)
                self.send(frame(0x8005, rid, fixed, 1), fd)
                os.close(fd)
            else:
                data = img if img is not None else bytes(n)
                self.send(frame(0x8005, rid, fixed + data + b"\0" * (-n % 8)))
        finally:
            unreserve(need)
            if self.job and self.job[0] == rid:
                self.job = None

    def cleanup(self):
        if self.job:
            self.job[1].set()
        with self.wlock:
            self.closed = True
        with lock:
            for m in self.meshes:
                state["used"] -= state["meshes"].pop(m)
            self.meshes.clear()
            state["clients"] -= 1
            state["per_uid"][self.uid] -= 1
            state["conns"].discard(self)
        try:
            self.s.close()
        except OSError:
            pass


def main():
    path = opt["--socket"]
    ls = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    ls.bind(path)
    os.chmod(path, 0o666)
    ls.listen(64)

    def term(*_):
        state["stopping"] = True
        with lock:
            conns = list(state["conns"])
        for c in conns:
            if c.job:
                c.job[1].set()
        time.sleep(0.1)
        for c in conns:
            try:
                c.s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        os._exit(0)

    signal.signal(signal.SIGTERM, term)
    while True:
        s, _ = ls.accept()
        uid = struct.unpack("3i", s.getsockopt(socket.SOL_SOCKET, socket.SO_PEERCRED, 12))[1]
        with lock:
            over = state["clients"] >= MAX_CLIENTS or state["per_uid"].get(uid, 0) >= PER_PEER
            if not over:
                state["clients"] += 1
                state["total"] += 1
                state["per_uid"][uid] = state["per_uid"].get(uid, 0) + 1
        if over:
            try:
                s.sendall(err_frame(0, 42, 0, "busy"))
            except OSError:
                pass
            s.close()
            continue
        c = Conn(s, uid)
        with lock:
            state["conns"].add(c)
        threading.Thread(target=c.run, daemon=True).start()


main()
