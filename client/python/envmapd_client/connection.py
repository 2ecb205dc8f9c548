"""One connection's life, from its socket's connect to its close: requests written under the ids the
Client gives them, frames read until a request's answer comes, events pushed meanwhile handed to the
Client, answers to renders sent ahead kept until they are taken. What outlives a connection (the
session: hello, subscription, renders not yet taken) is the Client's; a reconnect is a new
Connection."""

from __future__ import annotations

import dataclasses
import os
import socket
from typing import Callable, Dict, Optional, Tuple

from .decoding import decode_event
from .errors import ProtocolError
from .limits import Limits
from .replies import Event, FrameHeader
from .stream import FrameStream
from .wire import HEADER_SIZE, MessageType

Answer = Tuple[FrameHeader, bytes, Optional[int]]  # a reply's header, body and the fd that came with it


@dataclasses.dataclass
class Traffic:
    """Whole frames moved, headers included, over every connection of a Client (a memfd frame's image
    travels in the fd, not here)."""

    sent: int = 0
    received: int = 0


class Connection:
    """A socket and what was read from it; any failure to read or write leaves it to be closed."""

    def __init__(self, sock: socket.socket, limits: Limits, on_event: Callable[[Event], None], traffic: Traffic):
        self.stream = FrameStream(sock, limits)
        self._on_event = on_event
        self._traffic = traffic
        # Renders sent ahead on this connection, by request id: None until their answer is read.
        self.ahead: Dict[int, Optional[Answer]] = {}

    def close(self) -> None:
        for answer in self.ahead.values():
            if answer is not None and answer[2] is not None:
                os.close(answer[2])
        self.ahead.clear()
        self.stream.close()

    def send(self, request: bytes) -> None:
        self.stream.send(request)
        self._traffic.sent += len(request)

    def read_answer(self, request_id: int) -> Answer:
        """Reads until the answer to request_id, or an error for the connection (id 0), arrives. The
        answers to renders sent ahead are kept in `ahead`, events handed on; anything else answers
        nobody waiting and is dropped."""
        while True:
            header, body, fd = self.read_frame()
            if header.msg_type == MessageType.EVENT:
                continue
            if header.request_id == request_id or header.request_id == 0:
                return header, body, fd
            if header.request_id in self.ahead and self.ahead[header.request_id] is None:
                self.ahead[header.request_id] = (header, body, fd)
                continue
            if fd is not None:
                os.close(fd)

    def take_answer(self, request_id: int) -> Answer:
        """The answer to a render sent ahead on this connection, read now if it has not come yet."""
        answer = self.ahead.pop(request_id, None)
        if answer is None:
            self.ahead[request_id] = None
            answer = self.read_answer(request_id)
            del self.ahead[request_id]
        return answer

    def read_frame(self, keep_partial: bool = False) -> Answer:
        """The next frame, whatever it is; an event is decoded and handed on (and still returned)."""
        header, body, fd = self.stream.read_frame(keep_partial)
        self._traffic.received += HEADER_SIZE + len(body)
        if header.msg_type == MessageType.EVENT:
            if header.request_id != 0 or header.flags:
                if fd is not None:
                    os.close(fd)
                raise ProtocolError("an event with a request id or flags")
            self._on_event(decode_event(body))
        return header, body, fd

