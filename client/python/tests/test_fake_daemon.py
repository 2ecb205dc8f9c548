"""The client against a scripted peer on a socketpair: fd passing, error pass-through, broken peers."""

import fcntl
import os
import socket
import struct
import threading

import pytest

import envmapd_client as ec


def hello_reply_frame(request_id, version=1):
    limits = ec.Limits().as_tuple()
    desc = b"fake"
    body = struct.pack("<8I", version, 2, 1, 1, 2, 1, len(desc), 0) + struct.pack("<8I", *limits)
    if version >= 2:  # requested_backend auto, no fallback reason (SPEC.md §5.12)
        body += struct.pack("<2I", ec.BackendRequest.AUTO, 0)
    body += struct.pack("<I", 1) + bytes(4) + struct.pack("<I", 0) + bytes(4) + struct.pack("<2I", 0, 1)
    body += struct.pack("<I", 2) + bytes(4) + desc + bytes(4)
    return ec.encode_frame(ec.MessageType.HELLO_REPLY, request_id, body)


def frame_body(width, height, delivery, pixels=b""):
    body = struct.pack("<6I7Q", width, height, 1, 0, delivery, 0, width * height * 4, 1, 0, 0, 0, 0, 0)
    return body + pixels + b"\0" * (-len(pixels) % 8)


class Peer:
    """Reads one request at a time and answers with what the test scripted."""

    def __init__(self, **options):
        self.ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        self.client = ec.Client(theirs, timeout=5, **options)
        self.bodies = []  # of the requests read, in order

    def read_request(self):
        header = ec.decode_header(self._exact(24))
        self.bodies.append(self._exact(header.body_length))
        return header

    def _exact(self, n):
        data = b""
        while len(data) < n:
            chunk = self.ours.recv(n - len(data))
            if not chunk:
                raise EOFError
            data += chunk
        return data

    def serve(self, answer):
        def run():
            try:
                header = self.read_request()
            except EOFError:
                return
            answer(self.ours, header)
        t = threading.Thread(target=run, daemon=True)
        t.start()
        return t


def test_hello_then_memfd_frame():
    peer = Peer()
    peer.serve(lambda s, h: s.sendall(hello_reply_frame(h.request_id)))
    assert peer.client.hello().server_description == "fake"
    pixels = bytes([1, 2, 3, 4, 5, 6, 7, 8])

    def answer(s, h):
        fd = os.memfd_create("frame", os.MFD_CLOEXEC | os.MFD_ALLOW_SEALING)
        os.write(fd, pixels)
        fcntl.fcntl(fd, fcntl.F_ADD_SEALS, fcntl.F_SEAL_SHRINK | fcntl.F_SEAL_GROW | fcntl.F_SEAL_WRITE | fcntl.F_SEAL_SEAL)
        frame = ec.encode_frame(ec.MessageType.FRAME, h.request_id, frame_body(2, 1, 1), ec.FLAG_FD_ATTACHED)
        s.sendmsg([frame], [(socket.SOL_SOCKET, socket.SCM_RIGHTS, struct.pack("i", fd))])
        os.close(fd)

    peer.serve(answer)
    frame = peer.client.render(ec.Render(width=2, height=1, delivery=ec.Delivery.MEMFD))
    assert frame.delivery == ec.Delivery.MEMFD and bytes(frame.data) == pixels


def test_daemon_error_is_passed_through_verbatim_and_connection_stays():
    peer = Peer()
    message = "render: width 0 is outside [1, 8192] \u2014 as sent"
    body = struct.pack("<4I", 21, 5, len(message.encode()), 0) + message.encode()
    body += b"\0" * (-len(body) % 8)
    peer.serve(lambda s, h: s.sendall(ec.encode_frame(ec.MessageType.ERROR, h.request_id, body)))
    with pytest.raises(ec.DaemonError) as err:
        peer.client.render(ec.Render(width=0))
    assert (err.value.code, err.value.failed_type, err.value.message) == (21, 5, message)
    peer.serve(lambda s, h: s.sendall(ec.encode_frame(ec.MessageType.PONG, h.request_id, struct.pack("<Q", 9))))
    assert peer.client.ping(9) == 9


def test_memfd_frame_without_fd_closes_the_client():
    peer = Peer()
    peer.serve(lambda s, h: s.sendall(
        ec.encode_frame(ec.MessageType.FRAME, h.request_id, frame_body(2, 1, 1), ec.FLAG_FD_ATTACHED)))
    with pytest.raises(ec.ProtocolError, match="without a file descriptor"):
        peer.client.render(ec.Render(width=2, height=1, delivery=ec.Delivery.MEMFD))
    with pytest.raises(ec.ConnectionClosed):
        peer.client.ping()


def test_unsealed_memfd_is_refused():
    peer = Peer()

    def answer(s, h):
        fd = os.memfd_create("frame", os.MFD_CLOEXEC)
        os.write(fd, bytes(8))
        frame = ec.encode_frame(ec.MessageType.FRAME, h.request_id, frame_body(2, 1, 1), ec.FLAG_FD_ATTACHED)
        s.sendmsg([frame], [(socket.SOL_SOCKET, socket.SCM_RIGHTS, struct.pack("i", fd))])
        os.close(fd)

    peer.serve(answer)
    with pytest.raises(ec.ProtocolError, match="seal"):
        peer.client.render(ec.Render(width=2, height=1, delivery=ec.Delivery.MEMFD))


def test_peer_closing_mid_frame_is_connection_closed():
    peer = Peer()

    def answer(s, h):
        s.sendall(ec.encode_frame(ec.MessageType.PONG, h.request_id, struct.pack("<Q", 1))[:20])
        s.close()

    peer.serve(answer)
    with pytest.raises(ec.ConnectionClosed):
        peer.client.ping(1)


# ---- Version 2 ------------------------------------------------------------------------------------


def hello_at(peer, version):
    """The client says hello and the peer chooses `version`; returns the (min, max) the client offered."""
    answering = peer.serve(lambda s, h: s.sendall(hello_reply_frame(h.request_id, version)))
    peer.client.hello()
    answering.join()
    return struct.unpack("<2I", peer.bodies[-1][:8])


def pong(s, h):
    body = struct.pack("<Q", 6) if h.msg_type == ec.MessageType.PING else None
    if body is None:  # anything but the expected ping: make the test fail on the client's side
        s.sendall(ec.encode_frame(ec.MessageType.ERROR, h.request_id, struct.pack("<4I", 63, h.msg_type, 0, 0)))
    else:
        s.sendall(ec.encode_frame(ec.MessageType.PONG, h.request_id, body))


def test_hello_offers_versions_1_to_4_and_a_v1_client_is_possible():
    peer = Peer()
    assert hello_at(peer, 4) == (1, 4)
    assert peer.client.version == 4
    old = Peer(min_version=1, max_version=1)
    assert hello_at(old, 1) == (1, 1)
    assert old.client.version == 1
    with pytest.raises(ValueError):
        ec.Client(socket.socketpair()[0], min_version=1, max_version=5)


def test_a_v1_client_refuses_a_v2_choice():
    peer = Peer(min_version=1, max_version=1)
    peer.serve(lambda s, h: s.sendall(hello_reply_frame(h.request_id, 2)))
    with pytest.raises(ec.ProtocolError, match="version 2"):
        peer.client.hello()
    with pytest.raises(ec.ConnectionClosed):
        peer.client.ping()


def test_version_2_calls_on_a_v2_session():
    peer = Peer()
    hello_at(peer, 2)
    peer.serve(lambda s, h: s.sendall(ec.encode_frame(ec.MessageType.ACK, h.request_id, b"")))
    peer.client.release_frame(77)
    assert peer.bodies[-1] == struct.pack("<Q", 77)
    figures = struct.pack("<11Q10I", *range(100, 121))
    peer.serve(lambda s, h: s.sendall(ec.encode_frame(ec.MessageType.RESOURCES, h.request_id, figures)))
    r = peer.client.resources()
    assert (r.memory_budget, r.work_bytes, r.max_memfd_frames, r.idle_timeout_ms) == (100, 108, 118, 120)
    message = b"keep_mesh: not this peer"
    err = struct.pack("<4I", 46, 0x000C, len(message), 0) + message + bytes(-len(message) % 8)
    peer.serve(lambda s, h: s.sendall(ec.encode_frame(ec.MessageType.ERROR, h.request_id, err)))
    with pytest.raises(ec.DaemonError) as e:
        peer.client.keep_mesh(3, 1)
    assert e.value.code == ec.ErrorCode.NOT_OWNER and e.value.code_name == "not_owner"
    assert peer.bodies[-1] == struct.pack("<2I", 3, 1)
    peer.serve(pong)
    assert peer.client.ping(6) == 6


def test_version_2_calls_on_a_v1_session_send_nothing():
    peer = Peer()
    hello_at(peer, 1)  # an old daemon
    for call in (lambda: peer.client.release_frame(1), peer.client.resources, lambda: peer.client.keep_mesh(0, 1)):
        with pytest.raises(ec.VersionError, match="needs protocol version 2"):
            call()
    peer.serve(pong)
    assert peer.client.ping(6) == 6  # the first request the peer read after hello


def test_unknown_type_answer_to_a_v2_request_leaves_the_client_usable():
    peer = Peer()
    hello_at(peer, 2)
    message = b"unknown message type 0x000b"
    err = struct.pack("<4I", 16, 0x000B, len(message), 0) + message + bytes(-len(message) % 8)
    peer.serve(lambda s, h: s.sendall(ec.encode_frame(ec.MessageType.ERROR, h.request_id, err)))
    with pytest.raises(ec.DaemonError) as e:
        peer.client.resources()
    assert e.value.code == ec.ErrorCode.UNKNOWN_MESSAGE_TYPE
    peer.serve(pong)
    assert peer.client.ping(6) == 6


def test_memfd_frame_then_release_frame():
    peer = Peer()
    hello_at(peer, 2)
    pixels = bytes(range(8))

    def answer(s, h):
        fd = os.memfd_create("frame", os.MFD_CLOEXEC | os.MFD_ALLOW_SEALING)
        os.write(fd, pixels)
        fcntl.fcntl(fd, fcntl.F_ADD_SEALS, fcntl.F_SEAL_SHRINK | fcntl.F_SEAL_GROW | fcntl.F_SEAL_WRITE | fcntl.F_SEAL_SEAL)
        body = struct.pack("<6I8Q", 2, 1, 1, 0, 1, 0, 8, 12, 0, 0, 0, 0, 0, 3)  # version 2: + the generation
        frame = ec.encode_frame(ec.MessageType.FRAME, h.request_id, body, ec.FLAG_FD_ATTACHED)
        s.sendmsg([frame], [(socket.SOL_SOCKET, socket.SCM_RIGHTS, struct.pack("i", fd))])
        os.close(fd)

    peer.serve(answer)
    frame = peer.client.render(ec.Render(width=2, height=1, delivery=ec.Delivery.MEMFD))
    assert bytes(frame.data) == pixels and frame.sequence == 12
    frame.data.close()  # map, use, unmap (the fd is closed already), then release
    peer.serve(lambda s, h: s.sendall(ec.encode_frame(ec.MessageType.ACK, h.request_id, b"")))
    peer.client.release_frame(frame.sequence)
    assert peer.bodies[-1] == struct.pack("<Q", 12)


def test_default_sockets_user_first_then_system(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    assert ec.default_socket_paths() == [str(tmp_path / "envmapd.sock"), ec.SYSTEM_SOCKET_PATH]
    monkeypatch.delenv("XDG_RUNTIME_DIR")
    assert ec.default_socket_paths() == [ec.SYSTEM_SOCKET_PATH]


def test_connect_without_a_path_falls_back_to_the_system_socket_and_names_both(tmp_path, monkeypatch):
    if os.path.exists(ec.SYSTEM_SOCKET_PATH):
        pytest.skip("a system envmapd runs here")
    monkeypatch.setenv("XDG_RUNTIME_DIR", str(tmp_path))
    with pytest.raises(ConnectionError) as info:
        ec.Client.connect_unix()
    message = str(info.value)
    assert message.index(str(tmp_path / "envmapd.sock")) < message.index(ec.SYSTEM_SOCKET_PATH)
    # The user's daemon, when there is one, is the first tried.
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(str(tmp_path / "envmapd.sock"))
    listener.listen(1)
    try:
        client = ec.Client.connect_unix(timeout=1.0)
        client.close()
    finally:
        listener.close()


def test_render_and_get_uvs_follow_the_sessions_layout():
    # Version 3 always carries a quality (the daemon's settings when none is given: 80 and 104 bytes);
    # version 2 cannot carry one and sends nothing.
    v3 = Peer()
    hello_at(v3, 3)
    refusal = struct.pack("<4I", 42, 5, 0, 0)
    answering = v3.serve(lambda s, h: s.sendall(ec.encode_frame(ec.MessageType.ERROR, h.request_id, refusal)))
    with pytest.raises(ec.DaemonError):
        v3.client.render(ec.Render())
    answering.join()
    assert len(v3.bodies[-1]) == 80 and v3.bodies[-1][64:] == bytes(16)
    v2 = Peer()
    hello_at(v2, 2)
    with pytest.raises(ec.VersionError, match="needs protocol version 3"):
        v2.client.render(ec.Render(quality=ec.RenderQuality.refined(0.25)))
    with pytest.raises(ec.VersionError, match="needs protocol version 3"):
        v2.client.get_uvs(ec.GetUvs(quality=ec.UvQuality()))
    # Version 3 cannot carry a preset; version 4 always does (96 and 112 bytes, zeros: the daemon's).
    with pytest.raises(ec.VersionError, match="needs protocol version 4"):
        v3.client.render(ec.Render(preset=ec.RenderPreset(preset=ec.QualityPreset.FAST)))
    v4 = Peer()
    hello_at(v4, 4)
    answering = v4.serve(lambda s, h: s.sendall(ec.encode_frame(ec.MessageType.ERROR, h.request_id, refusal)))
    with pytest.raises(ec.DaemonError):
        v4.client.get_uvs(ec.GetUvs())
    answering.join()
    assert len(v4.bodies[-1]) == 112 and v4.bodies[-1][96:] == bytes(16)
    answering = v4.serve(lambda s, h: s.sendall(ec.encode_frame(ec.MessageType.ERROR, h.request_id, refusal)))
    with pytest.raises(ec.DaemonError):
        v4.client.render(ec.Render(preset=ec.RenderPreset(preset=ec.QualityPreset.REFERENCE, samples_per_axis=3)))
    answering.join()
    assert len(v4.bodies[-1]) == 96 and struct.unpack_from("<4I", v4.bodies[-1], 80) == (3, 0, 3, 0)
