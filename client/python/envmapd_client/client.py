"""The connection to a daemon: Client, one blocking session (hello, then requests, each answered before
the next is sent, except renders sent ahead), with the version checks of SPEC.md §8 made before
anything is sent, and, given a ReconnectPolicy, resumed after the daemon goes away (reconnect)."""

from __future__ import annotations

import collections
import dataclasses
import functools
import logging
import os
import socket
import time
from typing import (Any, Callable, Concatenate, Deque, Dict, List, Optional, ParamSpec, Sequence, Set, Tuple, TypeVar,
                    Union)

from .connection import Connection, Traffic
from .decoding import (_decode_mesh_id, _decode_pong, decode_atlas, decode_error, decode_frame,
                       decode_hello_reply, decode_resources, decode_stats, decode_uv_buffer)
from .encoding import (EnvironmentImage, GetUvs, Render, RenderPreset, RenderQuality, UvPreset, UvQuality,
                       encode_get_atlas,
                       encode_get_resources, encode_get_stats, encode_get_uvs, encode_hello, encode_keep_mesh,
                       encode_ping, encode_release_frame, encode_release_mesh, encode_render, encode_select_scene,
                       encode_subscribe, encode_upload_environment, encode_upload_mesh)
from .enums import ALL_EVENTS, Delivery, ErrorCode, ImageFormat, RoomKind
from .errors import ConnectionClosed, DaemonError, EnvmapdError, ProtocolError, UsageError, VersionError
from .limits import Limits
from .memfd import map_sealed_memfd
from .reconnect import ReconnectPolicy, Reconnected, is_attempt_failure, is_connection_loss
from .replies import Atlas, Event, Frame, FrameHeader, HelloReply, Resources, UvBuffer
from .sockets import open_tcp, open_unix
from .wire import FIRST_VERSION, MAX_PROTOCOL_VERSION, MIN_PROTOCOL_VERSION, MessageType

MAX_RENDERS_AHEAD = 4  # renders sent with send_render and not yet taken (libenvmapd-client's too)

_log = logging.getLogger("envmapd_client")
_P = ParamSpec("_P")
_R = TypeVar("_R")


def _resumable(call: Callable[Concatenate[Client, _P], _R]) -> Callable[Concatenate[Client, _P], _R]:
    """A request method that, on a client with a reconnect policy, survives the daemon going away: the
    client reconnects and the method runs again, in the new session's layout (Client._resuming)."""

    @functools.wraps(call)
    def resuming(self: Client, /, *args: _P.args, **kwargs: _P.kwargs) -> _R:
        return self._resuming(lambda: call(self, *args, **kwargs))

    return resuming


class Client:
    """A blocking client: one request at a time, each answered before the next is sent; renders only
    may also be sent ahead (send_render) and their frames taken later (take_frame).

    reconnect: a ReconnectPolicy (True: the default one) makes the client resume when the daemon goes
    away, with `connector` opening a new socket to the same place (connect_unix and connect_tcp pass
    it); see envmapd_client.reconnect for what is redone."""

    def __init__(self, sock: socket.socket, timeout: float = 30.0, limits: Limits = Limits(),
                 min_version: int = MIN_PROTOCOL_VERSION, max_version: int = MAX_PROTOCOL_VERSION,
                 reconnect: Union[ReconnectPolicy, bool, None] = None,
                 connector: Optional[Callable[[], socket.socket]] = None):
        if not MIN_PROTOCOL_VERSION <= min_version <= max_version <= MAX_PROTOCOL_VERSION:
            raise ValueError(f"versions {min_version}..{max_version} are not within "
                             f"{MIN_PROTOCOL_VERSION}..{MAX_PROTOCOL_VERSION}")
        self._policy = ReconnectPolicy() if reconnect is True else reconnect or None
        if self._policy is not None and connector is None:
            raise ValueError("reconnect needs a connector that opens a new socket (connect_unix and "
                             "connect_tcp pass one)")
        self._connector = connector
        self._timeout = timeout
        self._limits = limits
        self._versions = (min_version, max_version)  # what hello offers
        self._traffic = Traffic()
        self._events: Deque[Event] = collections.deque(maxlen=64)  # pushed, not yet taken
        self._connection: Optional[Connection] = self._connection_on(sock)
        self._next_id = 1  # over all connections, so that a render sent again keeps its id
        self.hello_reply: Optional[HelloReply] = None
        # Renders sent ahead and not yet taken, by request id: each one's request, to send it again
        # after a reconnect (its answer, once read, is its connection's).
        self._ahead: Dict[int, Render] = {}
        # What a reconnect redoes: the hello sent (its client name) and the subscription.
        self._hello_name: Optional[str] = None
        self._subscription: Optional[int] = None
        # With a policy: the memfd sequences this connection handed out and not yet released, and
        # those of connections before it, whose release_frame is a no-op (they died with it).
        self._memfd_sequences: Set[int] = set()
        self._stale_sequences: Set[int] = set()
        self.reconnects = 0  # how often this client has reconnected (Reconnected.count)
        self._closed = False  # by close(): never reconnected
        self._in_on_reconnect = False
        self._dropped_by = ""  # what dropped the connection a later call reconnects

    @classmethod
    def connect_unix(cls, path: Optional[str] = None, timeout: float = 30.0, **options: Any) -> "Client":
        """options: limits, min_version, max_version, reconnect (as the constructor's). Without a path,
        tries default_socket_paths() in order (again on each reconnect); when none answers, the OSError
        names each one tried."""
        return cls(open_unix(path, timeout), timeout, connector=lambda: open_unix(path, timeout), **options)

    @classmethod
    def connect_tcp(cls, host: str, port: int, timeout: float = 30.0, **options: Any) -> "Client":
        return cls(open_tcp(host, port, timeout), timeout, connector=lambda: open_tcp(host, port, timeout), **options)

    @property
    def bytes_sent(self) -> int:
        """Whole frames this client has sent, headers included: for measuring a thin client's traffic."""
        return self._traffic.sent

    @property
    def bytes_received(self) -> int:
        """Whole frames received, headers included (a memfd frame's image travels in the fd, not here)."""
        return self._traffic.received

    @property
    def version(self) -> int:
        """The protocol version hello settled on; 0 before hello."""
        return self.hello_reply.version if self.hello_reply else 0

    def close(self) -> None:
        self._closed = True
        self._drop()
        self._ahead.clear()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- requests --

    @_resumable
    def hello(self, client_name: str = "envmapd_client.py") -> HelloReply:
        return self._hello(client_name)

    @_resumable
    def select_scene(self, object_kind: int, params: Sequence[Union[int, float]], room: int = RoomKind.BUILTIN_ROOM,
                     room_half_size: float = 4.0, object_transform: Optional[Sequence[float]] = None) -> None:
        self._call(lambda rid: encode_select_scene(rid, object_kind, params, room, room_half_size, object_transform),
                   MessageType.ACK)

    @_resumable
    def upload_mesh(self, positions: Sequence[Sequence[float]], normals: Sequence[Sequence[float]],
                    indices: Sequence[int]) -> Tuple[int, int]:
        body, _ = self._call(lambda rid: encode_upload_mesh(rid, positions, normals, indices), MessageType.MESH_UPLOADED)
        return _decode_mesh_id(body)

    @_resumable
    def release_mesh(self, index: int, generation: int) -> None:
        self._call(lambda rid: encode_release_mesh(rid, index, generation), MessageType.ACK)

    @_resumable
    def upload_environment(self, layout: int, images: Sequence[EnvironmentImage],
                           exposure_stops: Optional[float] = None) -> None:
        """In the session's layout: version 2 with exposure_stops (0 unless given: stops added to the
        daemon's --env-exposure for HDR images); version 1 cannot carry an exposure or HDR images."""
        hdr = any(im.image_format in (ImageFormat.RADIANCE_HDR, ImageFormat.OPENEXR) for im in images)
        if hdr or exposure_stops is not None:
            self._need_version(2, "upload_environment with HDR images or an exposure")
        exposure = (0.0 if exposure_stops is None else exposure_stops) if self.version >= 2 else None
        self._call(lambda rid: encode_upload_environment(rid, layout, images, exposure), MessageType.ACK)

    @_resumable
    def render(self, request: Render) -> Frame:
        """In the session's layout: version 3 with request.quality, version 4 with request.preset too
        (the daemon's settings when None); versions 1 and 2 cannot carry a quality, version 3 no
        preset (VersionError)."""
        request = self._session_render(request)
        body, header, fd = self._call_with_fd(lambda rid: encode_render(rid, request), MessageType.FRAME)
        return self._frame_of(body, header, fd)

    @_resumable
    def send_render(self, request: Render) -> int:
        """Sends a render without waiting for its frame and returns its request id for take_frame.
        The daemon makes a render's UV buffer while it draws the connection's previous frame (SPEC.md
        §10), so a client that sends its next pose before it takes the current frame gets frames at
        the rate of the GL work, not of the UV pass plus the GL work plus the round trip. The frames
        come in the order the renders were sent. The daemon keeps one render pending per connection
        and one or two in flight: one sent while another is still pending supersedes it (its
        take_frame raises DaemonError, code SUPERSEDED). At most MAX_RENDERS_AHEAD may be
        outstanding (UsageError, nothing sent); other calls meanwhile keep their answers. After a
        reconnect, the renders not yet taken are sent again under their ids."""
        session_request = self._session_render(request)
        if len(self._ahead) >= MAX_RENDERS_AHEAD:
            raise UsageError(f"{len(self._ahead)} renders are already sent ahead (MAX_RENDERS_AHEAD = "
                             f"{MAX_RENDERS_AHEAD}): take_frame one first")
        request_id = self._send(lambda rid: encode_render(rid, session_request))
        self._connected().ahead[request_id] = None
        self._ahead[request_id] = request
        return request_id

    @_resumable
    def take_frame(self, request_id: int) -> Frame:
        """The frame of a render sent with send_render, waiting for it if it has not come yet; the
        daemon's error for it raises DaemonError. Each frame is taken once (UsageError after)."""
        if request_id not in self._ahead:
            raise UsageError(f"no render sent ahead has request id {request_id} (or its frame was taken)")
        answer = self._reading(lambda connection: connection.take_answer(request_id))
        try:
            body, header, fd = self._checked(answer[0], answer[1], answer[2], MessageType.FRAME)
        except (OSError, EnvmapdError) as e:
            if not (self._may_reconnect() and is_connection_loss(e)):  # shutting_down: sent again after the reconnect
                del self._ahead[request_id]
            raise
        del self._ahead[request_id]
        return self._frame_of(body, header, fd)

    def _session_render(self, request: Render) -> Render:
        if request.quality is not None:
            self._need_version(3, "render with a quality")
        elif self.version >= 3:
            request = dataclasses.replace(request, quality=RenderQuality())
        if request.preset is not None:
            self._need_version(4, "render with a quality preset")
        elif self.version >= 4:
            request = dataclasses.replace(request, preset=RenderPreset())
        return request

    def _frame_of(self, body: bytes, header: FrameHeader, fd: Optional[int]) -> Frame:
        try:
            frame = decode_frame(body, header.flags, self._limits, self.version)
        except ProtocolError:
            if fd is not None:
                os.close(fd)
            self._drop()
            raise
        if frame.delivery == Delivery.MEMFD:
            try:
                if fd is None:  # decode_frame checked FD_ATTACHED, and the stream gave it its fd
                    raise ProtocolError("frame: memfd delivery without a file descriptor")
                frame.data = map_sealed_memfd(fd, frame.byte_length)
            except ProtocolError:
                self._drop()
                raise
            self._handed_out(frame.sequence)
        return frame

    @_resumable
    def get_uvs(self, request: GetUvs) -> UvBuffer:
        """In the session's layout, as render's."""
        if request.quality is not None:
            self._need_version(3, "get_uvs with a quality")
        elif self.version >= 3:
            request = dataclasses.replace(request, quality=UvQuality())
        if request.preset is not None:
            self._need_version(4, "get_uvs with a quality preset")
        elif self.version >= 4:
            request = dataclasses.replace(request, preset=UvPreset())
        body, _ = self._call(lambda rid: encode_get_uvs(rid, request), MessageType.UV_BUFFER)
        return decode_uv_buffer(body, self._limits, self.version)

    @_resumable
    def stats(self) -> Dict[str, int]:
        body, _ = self._call(encode_get_stats, MessageType.STATS)
        return decode_stats(body, self.version)

    @_resumable
    def ping(self, payload: int = 0) -> int:
        body, _ = self._call(lambda rid: encode_ping(rid, payload), MessageType.PONG)
        return _decode_pong(body)

    # -- version 2 --

    @_resumable
    def release_frame(self, sequence: int) -> None:
        """Done with the memfd frame of `sequence`: call it after frame.data.close() (SPEC.md §6.1). A
        frame of a connection before a reconnect was released when that connection closed: nothing
        is sent for it."""
        if sequence in self._stale_sequences:
            self._stale_sequences.discard(sequence)
            return
        self._need_type(MessageType.RELEASE_FRAME)
        self._call(lambda rid: encode_release_frame(rid, sequence), MessageType.ACK)
        self._memfd_sequences.discard(sequence)

    @_resumable
    def resources(self) -> Resources:
        self._need_type(MessageType.GET_RESOURCES)
        body, _ = self._call(encode_get_resources, MessageType.RESOURCES)
        return decode_resources(body)

    @_resumable
    def keep_mesh(self, index: int, generation: int) -> None:
        self._need_type(MessageType.KEEP_MESH)
        self._call(lambda rid: encode_keep_mesh(rid, index, generation), MessageType.ACK)

    @_resumable
    def get_atlas(self, image_format: int = ImageFormat.PNG, delivery: int = Delivery.INLINE, level: int = 0) -> Atlas:
        """The daemon's atlas, or one of its mip levels (SPEC.md §5.17); a memfd one is released like a
        frame (release_frame). A level the atlas does not have is the daemon's limit_exceeded."""
        self._need_type(MessageType.GET_ATLAS)
        body, header, fd = self._call_with_fd(lambda rid: encode_get_atlas(rid, image_format, delivery, level),
                                              MessageType.ATLAS)
        try:
            atlas = decode_atlas(body, header.flags, self._limits)
            if atlas.delivery == Delivery.MEMFD:
                if fd is None:  # as for a frame: the flag was checked, the fd given
                    raise ProtocolError("atlas: memfd delivery without a file descriptor")
                atlas.data = map_sealed_memfd(fd, atlas.byte_length)
                fd = None
                self._handed_out(atlas.sequence)
        except ProtocolError:
            if fd is not None:
                os.close(fd)
            self._drop()
            raise
        return atlas

    @_resumable
    def subscribe(self, events: int = ALL_EVENTS) -> None:
        """Push these EventKind bits from now on (0: none); a reconnect subscribes the new session."""
        self._subscribe(events)

    def take_events(self) -> List[Event]:
        """The events received so far (during calls or wait_event), oldest first."""
        out = list(self._events)
        self._events.clear()
        return out

    def wait_event(self, timeout: float) -> Optional[Event]:
        """The next event, waiting at most `timeout` seconds; None when none came. With a reconnect
        policy a lost connection is reconnected first, however long that takes, and the wait goes on
        for what is left of `timeout`."""
        deadline = time.monotonic() + timeout
        return self._resuming(lambda: self._wait_event_until(deadline))

    def _wait_event_until(self, deadline: float) -> Optional[Event]:
        if self._events:
            return self._events.popleft()
        connection = self._connected()
        sock = connection.stream.sock
        previous = sock.gettimeout()
        try:
            while not self._events:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                sock.settimeout(left)
                try:
                    header, body, fd = connection.read_frame(keep_partial=True)
                except socket.timeout:
                    return None
                if fd is not None:
                    os.close(fd)
        except (OSError, EnvmapdError):
            self._drop()
            raise
        finally:
            if self._connection is connection:
                sock.settimeout(previous)
        return self._events.popleft()

    # -- resuming --

    def _resuming(self, call: Callable[[], _R]) -> _R:
        """Runs `call`; with a policy, a connection loss reconnects and runs it again (up to
        policy.retries times), and a connection an earlier failure dropped is reconnected first."""
        retries = 0
        while True:
            if self._connection is None and self._may_reconnect():
                self._reconnect(self._dropped_by or "the connection was dropped")
            try:
                return call()
            except (OSError, EnvmapdError) as e:
                if not self._may_reconnect() or not is_connection_loss(e) or retries >= self._retries():
                    if self._connection is None:
                        self._dropped_by = f"{type(e).__name__}: {e}"
                    raise
                retries += 1
                self._reconnect(f"{type(e).__name__}: {e}")

    def _may_reconnect(self) -> bool:
        return self._policy is not None and not self._closed and not self._in_on_reconnect

    def _retries(self) -> int:
        return self._policy.retries if self._policy is not None else 0

    def _reconnect(self, cause: str) -> None:
        """Connects again, waiting between attempts as the policy says, until the session is whole again
        (_open_session) and on_reconnect has run; raises ConnectionClosed after give_up_after."""
        policy, connector = self._policy, self._connector
        assert policy is not None and connector is not None  # _may_reconnect
        self._drop()
        self._forget_memfds()
        lost_at = time.monotonic()
        _log.warning("envmapd connection lost (%s); reconnecting", cause)
        for attempts, delay in enumerate(policy.delays(), start=1):
            try:
                self._open_session(connector)
            except (OSError, EnvmapdError) as e:
                self._drop()
                if not is_attempt_failure(e):  # the new daemon refused the session: no use trying again
                    raise
                failure = e
            else:
                self.reconnects += 1
                info = Reconnected(self.reconnects, attempts, time.monotonic() - lost_at, cause, self.hello_reply)
                _log.info("envmapd reconnected after %.3f s (%d attempts)", info.downtime_s, attempts)
                try:
                    self._notify(policy, info)
                    return
                except (OSError, EnvmapdError) as e:
                    if not is_connection_loss(e):  # on_reconnect's own failure: the connection stays
                        raise
                    failure = e
            self._drop()
            self._forget_memfds()
            if policy.give_up_after is not None and time.monotonic() - lost_at + delay > policy.give_up_after:
                self._dropped_by = cause
                raise ConnectionClosed(f"envmapd did not come back within {policy.give_up_after} s "
                                       f"({attempts} attempts; the last: {failure})") from failure
            time.sleep(delay)
        raise AssertionError("ReconnectPolicy.delays() ended")  # it has no end

    def _notify(self, policy: ReconnectPolicy, info: Reconnected) -> None:
        """on_reconnect, during which a connection loss is not resumed (the attempt fails instead)."""
        if policy.on_reconnect is None:
            return
        self._in_on_reconnect = True
        try:
            policy.on_reconnect(info)
        finally:
            self._in_on_reconnect = False

    def _open_session(self, connector: Callable[[], socket.socket]) -> None:
        """A new connection with the old session's state: hello (when it was sent), the subscription
        and the renders sent ahead and not yet taken, sent again under their request ids."""
        self._connection = self._connection_on(connector())
        if self._hello_name is not None:
            self._hello(self._hello_name)
            if self._subscription is not None and self.version >= FIRST_VERSION[MessageType.SUBSCRIBE]:
                self._subscribe(self._subscription)
        for request_id, request in sorted(self._ahead.items()):
            self._write(encode_render(request_id, self._session_render(request)))
            self._connected().ahead[request_id] = None

    def _connection_on(self, sock: socket.socket) -> Connection:
        sock.settimeout(self._timeout)
        return Connection(sock, self._limits, self._events.append, self._traffic)

    def _forget_memfds(self) -> None:
        """The lost connection's memfd frames were released with it: their release_frame is a no-op."""
        self._stale_sequences |= self._memfd_sequences
        self._memfd_sequences.clear()

    def _handed_out(self, sequence: int) -> None:
        # Only a client that reconnects needs to know which connection a memfd came from.
        if self._policy is not None and self.version >= 2:
            self._memfd_sequences.add(sequence)

    # -- plumbing --

    def _hello(self, client_name: str) -> HelloReply:
        low, high = self._versions
        body, _ = self._call(lambda rid: encode_hello(rid, client_name, low, high), MessageType.HELLO_REPLY)
        reply = decode_hello_reply(body, self._limits)
        if not low <= reply.version <= high:
            self._drop()
            raise ProtocolError(f"the daemon chose protocol version {reply.version}, outside {low}..{high}")
        self.hello_reply = reply
        self._hello_name = client_name
        return reply

    def _subscribe(self, events: int) -> None:
        self._need_type(MessageType.SUBSCRIBE)
        self._call(lambda rid: encode_subscribe(rid, events), MessageType.ACK)
        self._subscription = events

    def _need_type(self, message: MessageType) -> None:
        self._need_version(FIRST_VERSION[message], message.name.lower())

    def _need_version(self, version: int, what: str) -> None:
        # An older session would only get unknown_message_type (or a body of the wrong length); before
        # hello the daemon answers hello_required itself.
        if self.hello_reply is not None and self.hello_reply.version < version:
            raise VersionError(f"{what} needs protocol version {version}; the daemon chose version {self.hello_reply.version}")

    def _connected(self) -> Connection:
        if self._connection is None:
            raise ConnectionClosed("the connection is closed")
        return self._connection

    def _reading(self, read: Callable[[Connection], _R]) -> _R:
        """`read` on the connection; a failure drops it (the stream is no longer at a frame boundary)."""
        try:
            return read(self._connected())
        except (OSError, EnvmapdError):
            self._drop()
            raise

    def _drop(self) -> None:
        """Closes the connection after a failure (or close()): the stream can no longer be trusted to be
        at a frame boundary. Without a policy the client is then closed; with one, the next call
        reconnects, and the renders sent ahead are kept to be sent again."""
        if self._connection is not None:
            self._connection.close()
            self._connection = None
        if self._policy is None:
            self._ahead.clear()

    def _call(self, encode: Callable[[int], bytes], expected: int) -> Tuple[bytes, FrameHeader]:
        """Sends one request and returns its reply's body and header; a reply that carries an fd is a
        broken daemon here (only frame and atlas do, through _call_with_fd)."""
        body, header, fd = self._call_with_fd(encode, expected)
        if fd is not None:
            os.close(fd)
            self._drop()
            raise ProtocolError("a file descriptor came with a message that carries none")
        return body, header

    def _call_with_fd(self, encode: Callable[[int], bytes], expected: int) -> Tuple[bytes, FrameHeader, Optional[int]]:
        request_id = self._send(encode)
        header, body, fd = self._reading(lambda connection: connection.read_answer(request_id))
        return self._checked(header, body, fd, expected)

    def _send(self, encode: Callable[[int], bytes]) -> int:
        """Sends one request under the next id and returns the id."""
        self._connected()
        request_id = self._next_id
        self._next_id += 1
        try:
            request = encode(request_id)
        except (OSError, EnvmapdError):
            self._drop()
            raise
        self._write(request)
        return request_id

    def _write(self, request: bytes) -> None:
        try:
            self._connected().send(request)
        except (OSError, EnvmapdError):
            self._drop()
            raise

    def _checked(self, header: FrameHeader, body: bytes, fd: Optional[int],
                 expected: int) -> Tuple[bytes, FrameHeader, Optional[int]]:
        """The reply as `expected`, or the daemon's error raised (DaemonError), or a broken peer."""
        if header.msg_type == MessageType.ERROR:
            if fd is not None:
                os.close(fd)
            code, failed_type, message = decode_error(body, self._limits)
            if header.request_id == 0 or code == ErrorCode.UNSUPPORTED_VERSION:
                self._drop()  # the daemon closes after these (SPEC.md §3, §8)
            raise DaemonError(code, failed_type, message, header.request_id)
        if header.msg_type != expected:
            if fd is not None:
                os.close(fd)
            self._drop()
            raise ProtocolError(f"expected message type {expected:#06x}, got {header.msg_type:#06x}")
        return body, header, fd
