"""One connection's socket as a stream of whole frames (SPEC.md §3, §6): what arrives is buffered (the
buffer grows with what arrives, never with what a header announces), each header is checked as soon as
its 24 bytes are there, and each frame flagged FD_ATTACHED is given the next file descriptor received,
in order."""

from __future__ import annotations

import array
import collections
import os
import socket
from typing import Deque, Optional, Tuple

from .decoding import decode_header
from .errors import ConnectionClosed, ProtocolError
from .limits import Limits
from .replies import FrameHeader
from .wire import FLAG_FD_ATTACHED, HEADER_SIZE


class FrameStream:
    """Owns the socket and the file descriptors received on it and not yet given to a frame."""

    def __init__(self, sock: socket.socket, limits: Limits):
        self.sock = sock
        self._limits = limits
        self._fds_allowed = sock.family == socket.AF_UNIX
        self._buffer = bytearray()
        self._fds: Deque[int] = collections.deque()  # received, not yet given to a frame (FIFO, §6)

    def close(self) -> None:
        while self._fds:
            os.close(self._fds.popleft())
        self.sock.close()

    def send(self, data: bytes) -> None:
        self.sock.sendall(data)

    def read_frame(self, keep_partial: bool = False) -> Tuple[FrameHeader, bytes, Optional[int]]:
        """The next frame: header, body and the fd that came with it (None unless FD_ATTACHED).
        keep_partial: a timeout may interrupt only before a whole frame is buffered (the bytes read so
        far stay for the next call), as wait_event needs."""
        if keep_partial:
            while len(self._buffer) < HEADER_SIZE or \
                    len(self._buffer) < HEADER_SIZE + decode_header(bytes(self._buffer[:HEADER_SIZE]), self._limits).body_length:
                self._receive()
        header = decode_header(self._read_exact(HEADER_SIZE), self._limits)
        body = self._read_exact(header.body_length)
        fd = None
        if header.flags & FLAG_FD_ATTACHED:
            if not self._fds:
                raise ProtocolError("a frame flagged FD_ATTACHED came without a file descriptor")
            fd = self._fds.popleft()
        if not self._buffer and self._fds:
            raise ProtocolError("the daemon passed a file descriptor with no frame to carry it")
        return header, body, fd

    def _read_exact(self, n: int) -> bytes:
        while len(self._buffer) < n:
            self._receive()
        out = bytes(self._buffer[:n])
        del self._buffer[:n]
        return out

    def _receive(self) -> None:
        space = socket.CMSG_SPACE(16 * 4) if self._fds_allowed else 0
        flags = socket.MSG_CMSG_CLOEXEC if self._fds_allowed else 0
        data, ancdata, msg_flags, _ = self.sock.recvmsg(256 * 1024, space, flags)
        for level, kind, payload in ancdata:
            if level == socket.SOL_SOCKET and kind == socket.SCM_RIGHTS:
                fds = array.array("i")
                fds.frombytes(payload[:len(payload) - len(payload) % fds.itemsize])
                self._fds.extend(fds)
        if msg_flags & socket.MSG_CTRUNC:
            raise ProtocolError("more file descriptors than one read can hold")
        if not data:
            raise ConnectionClosed("the daemon closed the connection")
        self._buffer += data
