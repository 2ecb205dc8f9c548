"""A render loop that survives a restart of the real daemon: the loop (a client made with reconnect=,
and nothing else for it) keeps calling render and release_frame while the test kills envmapd (SIGKILL,
as a crash, or SIGTERM, as systemd's stop) and starts a new one on the same socket. The loop's next
frame comes from the new daemon, after its READY=1, with the same pixels as before the restart.

The `daemon` fixture decides whether this machine can run envmapd at all (binary, software GL); the
daemons here are started the same way, so one that does not start is a failure. The time from the new
daemon's READY=1 to the loop's first frame is printed and recorded as the test's property
ready_to_frame_s (junit XML); only generous timeouts bound it."""

import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

import pytest

import envmapd_client as ec

# Linux's SO_TIMESTAMPNS (asm-generic and x86), which Python's socket module does not name: each datagram
# then comes with the kernel's CLOCK_REALTIME of its arrival, a struct timespec.
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)
POSE = ec.Render(eye=(0.6, 1.2, 3.2), width=64, height=48, delivery=ec.Delivery.MEMFD)


class NotifySocket:
    """A NOTIFY_SOCKET as systemd's: the daemon's sd_notify datagrams, with the kernel's arrival time."""

    def __init__(self, path):
        self.path = path
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
        self.sock.bind(path)
        self.sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)

    def ready_time(self, timeout):
        """The CLOCK_REALTIME instant READY=1 arrived, waiting at most `timeout` s; None if it did not."""
        deadline = time.monotonic() + timeout
        while (left := deadline - time.monotonic()) > 0:
            self.sock.settimeout(left)
            try:
                data, ancdata, _, _ = self.sock.recvmsg(4096, socket.CMSG_SPACE(16))
            except socket.timeout:
                return None
            if b"READY=1" in data.split(b"\n"):
                for level, kind, payload in ancdata:
                    if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS:
                        half = len(payload) // 2  # two longs
                        seconds, nanoseconds = (int.from_bytes(payload[:half], sys.byteorder),
                                                int.from_bytes(payload[half:], sys.byteorder))
                        return seconds + nanoseconds * 1e-9
                raise AssertionError("READY=1 came without its SO_TIMESTAMPNS arrival time")
        return None


def start_envmapd(binary, sock, directory, name):
    """envmapd on `sock` as the `daemon` fixture starts it, with its own NOTIFY_SOCKET; returns the
    process, its log and the instant of its READY=1."""
    notify = NotifySocket(os.path.join(directory, name + ".notify"))
    log = open(os.path.join(directory, name + ".log"), "w+")
    proc = subprocess.Popen([binary, "--socket", sock, "--backend", "egl-surfaceless", "--face-size", "64",
                             "--sphere-triangles", "800"], stderr=log, env=dict(os.environ, NOTIFY_SOCKET=notify.path))
    ready = notify.ready_time(60)
    notify.sock.close()
    if ready is None:
        proc.kill()
        proc.wait()
        log.seek(0)
        pytest.fail(f"{name}: envmapd sent no READY=1 within 60 s, though the daemon fixture's started: "
                    + log.read()[-1000:])
    return proc, log, ready


class RenderLoop(threading.Thread):
    """What a kiosk's renderer does: render, use the frame, release it, again; no code for restarts."""

    def __init__(self, sock):
        super().__init__(daemon=True)
        self.client = ec.Client.connect_unix(sock, timeout=30, reconnect=ec.ReconnectPolicy(give_up_after=60))
        self.client.hello("restart-loop")
        self.client.subscribe(ec.ALL_EVENTS)
        self.frames = []  # (CLOCK_REALTIME when it came, client.reconnects then, pixels)
        self.failure = None
        self.stop = threading.Event()
        self.progress = threading.Condition()

    def run(self):
        try:
            while not self.stop.is_set():
                frame = self.client.render(POSE)
                arrived, reconnects = time.time(), self.client.reconnects  # release_frame may reconnect too
                pixels = bytes(frame.data)
                frame.data.close()
                self.client.release_frame(frame.sequence)
                with self.progress:
                    self.frames.append((arrived, reconnects, pixels))
                    self.progress.notify_all()
        except BaseException as e:  # the test reports it
            self.failure = e
            with self.progress:
                self.progress.notify_all()

    def wait_for(self, predicate, timeout):
        with self.progress:
            return self.progress.wait_for(lambda: self.failure is not None or predicate(self.frames), timeout)


@pytest.mark.parametrize("stop_signal", [signal.SIGKILL, signal.SIGTERM], ids=["crash", "stop"])
def test_a_render_loop_gets_its_next_frame_from_the_restarted_daemon(daemon, stop_signal, record_property):
    binary = os.environ["ENVMAPD_BINARY"]  # the daemon fixture checked it
    with tempfile.TemporaryDirectory(prefix="envmapd-restart-") as tmp:
        sock = os.path.join(tmp, "envmapd.sock")
        first, first_log, _ = start_envmapd(binary, sock, tmp, "first")
        loop = RenderLoop(sock)
        second = None
        try:
            loop.start()
            assert loop.wait_for(lambda frames: len(frames) >= 3, 60) and loop.failure is None, loop.failure
            first.send_signal(stop_signal)
            first.wait(timeout=30)
            second, second_log, ready = start_envmapd(binary, sock, tmp, "second")
            assert loop.wait_for(lambda frames: frames[-1][1] >= 1, 60), "no frame came from the new daemon"
            assert loop.failure is None, loop.failure
            loop.stop.set()
            loop.join(timeout=30)
            assert not loop.is_alive() and loop.failure is None, loop.failure
        finally:
            loop.stop.set()
            for proc in (first, second):
                if proc is not None and proc.poll() is None:
                    proc.kill()
                    proc.wait()
        before = [pixels for _, reconnects, pixels in loop.frames if reconnects == 0]
        after = [(arrived, pixels) for arrived, reconnects, pixels in loop.frames if reconnects == 1]
        assert before and after and loop.client.reconnects == 1
        arrived, pixels = after[0]
        # The frame was drawn by the new daemon, which sends READY=1 before it serves anyone.
        assert arrived > ready
        assert pixels == before[0]  # the same scene and pose: the same picture
        if stop_signal == signal.SIGTERM:  # a daemon that stops says so to its subscribers first
            kinds = [e.kind for e in loop.client.take_events()]
            assert ec.EventKind.SHUTTING_DOWN in kinds, kinds
        loop.client.close()
        record_property("ready_to_frame_s", round(arrived - ready, 4))
        print(f"\n{signal.Signals(stop_signal).name}: the loop's first frame came {arrived - ready:.3f} s after the "
              f"new daemon's READY=1 ({len(before)} frames before the restart)")
        first_log.close()
        second_log.close()
