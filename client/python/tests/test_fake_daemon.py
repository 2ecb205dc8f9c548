"""The client against a scripted peer on a socketpair: fd passing, error pass-through, broken peers."""

import fcntl
import os
import socket
import struct
import threading

import pytest

import envmapd_client as ec


def hello_reply_frame(request_id):
    limits = ec.Limits().as_tuple()
    desc = b"fake"
    body = struct.pack("<8I", 1, 2, 1, 1, 2, 1, len(desc), 0) + struct.pack("<8I", *limits)
    body += struct.pack("<I", 1) + bytes(4) + struct.pack("<I", 0) + bytes(4) + struct.pack("<2I", 0, 1)
    body += struct.pack("<I", 2) + bytes(4) + desc + bytes(4)
    return ec.encode_frame(ec.MessageType.HELLO_REPLY, request_id, body)


def frame_body(width, height, delivery, pixels=b""):
    body = struct.pack("<6I7Q", width, height, 1, 0, delivery, 0, width * height * 4, 1, 0, 0, 0, 0, 0)
    return body + pixels + b"\0" * (-len(pixels) % 8)


class Peer:
    """Reads one request at a time and answers with what the test scripted."""

    def __init__(self):
        self.ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        self.client = ec.Client(theirs, timeout=5)

    def read_request(self):
        header = ec.decode_header(self._exact(24))
        self._exact(header.body_length)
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
