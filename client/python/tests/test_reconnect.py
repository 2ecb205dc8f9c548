"""Reconnect against a scripted daemon on a Unix socket that goes away and comes back: what is redone
(hello, subscribe, renders sent ahead), what is not sent again (release_frame of a lost connection's
frame), the backoff, giving up, and the bounds on sending one call again."""

import fcntl
import os
import socket
import struct
import tempfile
import threading
import time

import pytest

import envmapd_client as ec
from test_fake_daemon import hello_reply_frame

T = ec.MessageType
RENDER_DELIVERY_OFFSET = next(at for name, _, at, _ in ec._WIRE_FIELDS["render"] if name == "delivery")


def frame_v2(request_id, sequence, delivery=ec.Delivery.INLINE):
    """A 2x1 raw frame in the version 2 layout (SPEC.md §5.7), its pixels inline or in `fd`."""
    pixels = bytes(range(8))
    body = struct.pack("<6I8Q", 2, 1, ec.RenderMode.ATLAS_PROJ, ec.ImageFormat.RAW_RGBA8, delivery, 0, 8, sequence,
                       0, 0, 0, 0, 0, 1)
    if delivery == ec.Delivery.INLINE:
        return ec.encode_frame(T.FRAME, request_id, body + pixels), None
    fd = os.memfd_create("frame", os.MFD_CLOEXEC | os.MFD_ALLOW_SEALING)
    os.write(fd, pixels)
    fcntl.fcntl(fd, fcntl.F_ADD_SEALS, fcntl.F_SEAL_SHRINK | fcntl.F_SEAL_GROW | fcntl.F_SEAL_WRITE | fcntl.F_SEAL_SEAL)
    return ec.encode_frame(T.FRAME, request_id, body, ec.FLAG_FD_ATTACHED), fd


def error_frame(request_id, code, message="as sent"):
    raw = message.encode()
    body = struct.pack("<4I", code, 0, len(raw), 0) + raw + bytes(-len(raw) % 8)
    return ec.encode_frame(T.ERROR, request_id, body)


class FakeDaemon:
    """Serves each connection on its own thread: hello (version 2), ping, subscribe, release_frame and
    renders (2x1 frames, sequence counting from 1 per daemon) unless `script(daemon, connection, header,
    body, sock)` answered first (returns True). stop() is the daemon going away; start() brings it back."""

    def __init__(self, path, script=None):
        self.path = path
        self.script = script
        self.connections = []  # per connection accepted: [(type, request_id, body)] of its requests
        self.sequence = 0
        self._listener = None
        self._socks = []

    def start(self):
        listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        listener.bind(self.path)
        listener.listen(8)
        self._listener, self.sequence = listener, 0
        threading.Thread(target=self._accept, args=(listener,), daemon=True).start()
        return self

    def stop(self, keep=None):
        """No more connections; every open one is shut down but `keep` (a script's, to answer first)."""
        listener, self._listener = self._listener, None
        listener.shutdown(socket.SHUT_RDWR)  # wakes the accepting thread
        listener.close()
        os.unlink(self.path)
        for s in self._socks:
            if s is not keep:
                try:
                    s.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
        self._socks = []

    def requests(self, connection):
        return [(t, rid) for t, rid, _ in self.connections[connection]]

    def _accept(self, listener):
        while True:
            try:
                sock, _ = listener.accept()
            except OSError:
                return
            self._socks.append(sock)
            log = []
            self.connections.append(log)
            threading.Thread(target=self._serve, args=(sock, len(self.connections) - 1, log), daemon=True).start()

    def _serve(self, sock, connection, log):
        try:
            while True:
                header = ec.decode_header(self._exact(sock, 24))
                body = self._exact(sock, header.body_length)
                log.append((header.msg_type, header.request_id, body))
                if self.script is None or not self.script(self, connection, header, body, sock):
                    self.answer(sock, header, body)
        except (EOFError, OSError):
            pass
        finally:
            sock.close()

    def answer(self, sock, header, body):
        rid = header.request_id
        if header.msg_type == T.HELLO:
            sock.sendall(hello_reply_frame(rid, version=2))
        elif header.msg_type == T.PING:
            sock.sendall(ec.encode_frame(T.PONG, rid, body))
        elif header.msg_type in (T.SUBSCRIBE, T.RELEASE_FRAME):
            sock.sendall(ec.encode_frame(T.ACK, rid, b""))
        elif header.msg_type == T.RENDER:
            self.sequence += 1
            delivery = struct.unpack_from("<I", body, RENDER_DELIVERY_OFFSET)[0]
            frame, fd = frame_v2(rid, self.sequence, delivery)
            if fd is None:
                sock.sendall(frame)
            else:
                sock.sendmsg([frame], [(socket.SOL_SOCKET, socket.SCM_RIGHTS, struct.pack("i", fd))])
                os.close(fd)
        else:
            raise AssertionError(f"the fake daemon got {header.msg_type:#06x}")

    @staticmethod
    def _exact(sock, n):
        data = b""
        while len(data) < n:
            chunk = sock.recv(n - len(data))
            if not chunk:
                raise EOFError
            data += chunk
        return data


@pytest.fixture
def path():
    with tempfile.TemporaryDirectory(prefix="envmapd-reconnect-") as tmp:
        yield os.path.join(tmp, "envmapd.sock")


FAST = dict(initial_delay=0.01, max_delay=0.05, give_up_after=20)


def restart_later(daemon, seconds):
    """The daemon goes away now and comes back after `seconds` (a thread, so that a call can wait)."""
    daemon.stop()
    t = threading.Timer(seconds, daemon.start)
    t.start()
    return t


def test_delays_grow_exponentially_to_the_cap():
    policy = ec.ReconnectPolicy(initial_delay=0.1, max_delay=1.0, multiplier=2.0, jitter=0.0)
    delays = policy.delays()
    assert [round(next(delays), 6) for _ in range(7)] == [0.1, 0.2, 0.4, 0.8, 1.0, 1.0, 1.0]
    jittered = ec.ReconnectPolicy(initial_delay=0.1, max_delay=1.0, jitter=0.5).delays()
    for d, nominal in zip(jittered, [0.1, 0.2, 0.4, 0.8, 1.0, 1.0]):
        assert nominal / 2 <= d <= nominal


@pytest.mark.parametrize("bad", [dict(initial_delay=0), dict(initial_delay=2, max_delay=1), dict(multiplier=0.5),
                                 dict(jitter=1.5), dict(give_up_after=0), dict(retries=-1)])
def test_bad_policies_are_refused(bad):
    with pytest.raises(ValueError):
        ec.ReconnectPolicy(**bad)


def test_reconnect_needs_a_way_to_connect_again():
    a, b = socket.socketpair()
    with pytest.raises(ValueError, match="connector"):
        ec.Client(a, reconnect=True)
    a.close()
    b.close()


def test_a_call_resumes_on_the_new_daemon_with_hello_and_subscription_redone(path):
    daemon = FakeDaemon(path).start()
    seen = []
    c = ec.Client.connect_unix(path, timeout=5, reconnect=ec.ReconnectPolicy(on_reconnect=seen.append, **FAST))
    c.hello("kiosk-loop")
    c.subscribe(1 << ec.EventKind.SCENE_CHANGED)
    assert c.ping(1) == 1
    restart_later(daemon, 0.3)
    assert c.ping(2) == 2  # waits for the daemon, then is answered by the new one
    assert c.reconnects == 1 and len(daemon.connections) == 2
    (hello, hello_id), (subscribe, subscribe_id), (ping, ping_id) = daemon.requests(1)
    assert (hello, subscribe, ping) == (T.HELLO, T.SUBSCRIBE, T.PING) and 3 < hello_id < subscribe_id < ping_id
    hello = daemon.connections[1][0][2]
    assert struct.unpack_from("<3I", hello) == (1, 4, len("kiosk-loop")) and b"kiosk-loop" in hello
    assert struct.unpack_from("<I", daemon.connections[1][1][2])[0] == 1 << ec.EventKind.SCENE_CHANGED
    (info,) = seen
    assert info.count == 1 and info.attempts >= 2 and info.hello_reply is c.hello_reply
    assert info.downtime_s > 0 and info.cause
    c.close()
    daemon.stop()


def test_without_a_policy_the_loss_is_raised_and_the_client_stays_closed(path):
    daemon = FakeDaemon(path).start()
    c = ec.Client.connect_unix(path, timeout=5)
    c.hello()
    daemon.stop()
    daemon.start()
    with pytest.raises((ec.ConnectionClosed, ConnectionError)):  # the end of the stream, or a broken pipe
        c.ping()
    with pytest.raises(ec.ConnectionClosed, match="closed"):
        c.ping()
    assert len(daemon.connections) == 1  # the first only: no reconnect
    daemon.stop()


def test_giving_up_raises_and_the_next_call_tries_again(path):
    daemon = FakeDaemon(path).start()
    c = ec.Client.connect_unix(path, timeout=5, reconnect=ec.ReconnectPolicy(
        initial_delay=0.01, max_delay=0.05, give_up_after=0.3))
    c.hello()
    daemon.stop()
    with pytest.raises(ec.ConnectionClosed, match="did not come back within 0.3 s"):
        c.ping(3)
    daemon.start()
    assert c.ping(4) == 4  # the dropped client reconnects first
    assert daemon.requests(0)[0][0] == T.HELLO and c.reconnects == 1
    c.close()
    daemon.stop()


def test_a_lost_connections_memfd_frame_is_released_without_a_request(path):
    daemon = FakeDaemon(path).start()
    c = ec.Client.connect_unix(path, timeout=5, reconnect=ec.ReconnectPolicy(**FAST))
    c.hello()
    frame = c.render(ec.Render(width=2, height=1, delivery=ec.Delivery.MEMFD))
    assert bytes(frame.data) == bytes(range(8))
    frame.data.close()
    restart_later(daemon, 0.1).join()
    c.release_frame(frame.sequence)  # its connection is gone: nothing to release on the new one
    again = c.render(ec.Render(width=2, height=1, delivery=ec.Delivery.MEMFD))
    again.data.close()
    c.release_frame(again.sequence)
    assert [t for t, _ in daemon.requests(1)] == [T.HELLO, T.RENDER, T.RELEASE_FRAME]
    c.close()
    daemon.stop()


def test_renders_sent_ahead_are_sent_again_under_their_ids(path):
    unanswered = threading.Event()

    def hold_renders(daemon, connection, header, body, sock):
        # The first daemon takes the renders and dies before answering them.
        if connection == 0 and header.msg_type == T.RENDER:
            if len(daemon.connections[0]) == 3:
                unanswered.set()
            return True
        return False

    daemon = FakeDaemon(path, hold_renders).start()
    c = ec.Client.connect_unix(path, timeout=5, reconnect=ec.ReconnectPolicy(**FAST))
    c.hello()
    first, second = c.send_render(ec.Render(width=2, height=1)), c.send_render(ec.Render(width=2, height=1))
    assert unanswered.wait(5)
    restart_later(daemon, 0.1)
    assert bytes(c.take_frame(first).data) == bytes(range(8))
    assert bytes(c.take_frame(second).data) == bytes(range(8))
    assert daemon.requests(1) == [(T.HELLO, 4), (T.RENDER, first), (T.RENDER, second)]
    c.close()
    daemon.stop()


def test_shutting_down_is_a_reconnect_and_on_reconnect_may_make_calls(path):
    def stopping(daemon, connection, header, body, sock):
        if connection == 0 and header.msg_type == T.PING:
            daemon.stop(keep=sock)  # it takes no new connections, answers, then closes this one
            sock.sendall(error_frame(header.request_id, ec.ErrorCode.SHUTTING_DOWN))
            sock.shutdown(socket.SHUT_RDWR)
            threading.Timer(0.1, daemon.start).start()
            return True
        return False

    daemon = FakeDaemon(path, stopping).start()
    c = ec.Client.connect_unix(path, timeout=5, reconnect=ec.ReconnectPolicy(
        on_reconnect=lambda info: c.ping(77), **FAST))
    c.hello()
    assert c.ping(5) == 5
    assert [t for t, _ in daemon.requests(1)] == [T.HELLO, T.PING, T.PING]
    assert daemon.connections[1][1][2] == struct.pack("<Q", 77)  # on_reconnect's ping came first
    c.close()
    daemon.stop()


def test_a_call_that_loses_every_connection_is_sent_a_bounded_number_of_times(path):
    def crash_on_ping(daemon, connection, header, body, sock):
        if header.msg_type == T.PING:
            sock.shutdown(socket.SHUT_RDWR)  # as a daemon that this request makes crash
            return True
        return False

    daemon = FakeDaemon(path, crash_on_ping).start()
    c = ec.Client.connect_unix(path, timeout=5, reconnect=ec.ReconnectPolicy(retries=2, **FAST))
    c.hello()
    with pytest.raises(ec.ConnectionClosed):
        c.ping()
    pings = sum(t == T.PING for log in daemon.connections for t, _, _ in log)
    assert pings == 3 and len(daemon.connections) == 3  # sent once, then again after each of 2 reconnects
    c.close()
    daemon.stop()


def test_a_timeout_is_raised_and_the_next_call_reconnects(path):
    def silent_once(daemon, connection, header, body, sock):
        return connection == 0 and header.msg_type == T.PING  # no answer: the client times out

    daemon = FakeDaemon(path, silent_once).start()
    c = ec.Client.connect_unix(path, timeout=0.3, reconnect=ec.ReconnectPolicy(**FAST))
    c.hello()
    with pytest.raises(TimeoutError):
        c.ping(1)
    assert c.ping(2) == 2
    assert [t for t, _ in daemon.requests(1)] == [T.HELLO, T.PING] and c.reconnects == 1
    c.close()
    daemon.stop()


def test_a_new_daemon_that_refuses_the_versions_ends_the_reconnect(path):
    def refuse_second_hello(daemon, connection, header, body, sock):
        if connection == 1 and header.msg_type == T.HELLO:
            sock.sendall(error_frame(header.request_id, ec.ErrorCode.UNSUPPORTED_VERSION))
            return True
        return False

    daemon = FakeDaemon(path, refuse_second_hello).start()
    c = ec.Client.connect_unix(path, timeout=5, reconnect=ec.ReconnectPolicy(**FAST))
    c.hello()
    restart_later(daemon, 0.05).join()
    started = time.monotonic()
    with pytest.raises(ec.DaemonError) as refused:
        c.ping()
    assert refused.value.code == ec.ErrorCode.UNSUPPORTED_VERSION
    assert len(daemon.connections) == 2 and time.monotonic() - started < 15  # not retried until give_up_after
    c.close()
    daemon.stop()


def test_wait_event_waits_through_a_restart_for_the_new_daemons_event(path):
    def push_after_subscribe(daemon, connection, header, body, sock):
        if connection == 1 and header.msg_type == T.SUBSCRIBE:
            sock.sendall(ec.encode_frame(T.ACK, header.request_id, b""))
            event = struct.pack("<2IQ", ec.EventKind.ENVIRONMENT_CHANGED, 0x3F, 7)
            sock.sendall(ec.encode_frame(T.EVENT, 0, event))
            return True
        return False

    daemon = FakeDaemon(path, push_after_subscribe).start()
    c = ec.Client.connect_unix(path, timeout=5, reconnect=ec.ReconnectPolicy(**FAST))
    c.hello()
    c.subscribe(1 << ec.EventKind.ENVIRONMENT_CHANGED)
    restart_later(daemon, 0.2)
    event = c.wait_event(timeout=10)
    assert event == ec.Event(ec.EventKind.ENVIRONMENT_CHANGED, 0x3F, 7)
    assert [t for t, _ in daemon.requests(1)] == [T.HELLO, T.SUBSCRIBE]
    c.close()
    daemon.stop()


def test_what_on_reconnect_raises_is_the_calls_and_the_connection_stays(path):
    def refuse(info):
        raise RuntimeError(f"the application's own failure after reconnect {info.count}")

    daemon = FakeDaemon(path).start()
    c = ec.Client.connect_unix(path, timeout=5, reconnect=ec.ReconnectPolicy(on_reconnect=refuse, **FAST))
    c.hello()
    restart_later(daemon, 0.05).join()
    with pytest.raises(RuntimeError, match="reconnect 1"):
        c.ping(1)
    assert c.ping(2) == 2  # on the connection made before on_reconnect raised
    assert len(daemon.connections) == 2 and [t for t, _ in daemon.requests(1)] == [T.HELLO, T.PING]
    c.close()
    daemon.stop()
