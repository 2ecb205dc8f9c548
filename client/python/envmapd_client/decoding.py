"""Replies from bytes: each decode_* reads one body (decode_header the 24 header bytes), checks every
length, count and reserved word before it is used, and raises ProtocolError for bytes that break
SPEC.md. Fixed fields are read by the wire schema of the connection's version (wire._wire_layout)."""

from __future__ import annotations

import array
import struct
import sys
from typing import Any, Dict, Tuple

from .enums import AtlasLayout, BackendRequest, Delivery, EventKind, ImageFormat
from .errors import ProtocolError
from .limits import Limits, atlas_level_count
from .replies import STATS_FIELDS, Atlas, Event, Frame, FrameHeader, HelloReply, Resources, UvBuffer, UvVertex
from .wire import (FLAG_FD_ATTACHED, FRAME_VERSION, HEADER, HEADER_SIZE, MAGIC, MIN_PROTOCOL_VERSION, _WIRE_FORMATS,
                   _wire_layout)


def decode_header(data: bytes, limits: Limits = Limits()) -> FrameHeader:
    """The 24 header bytes, checked as SPEC.md §3 says (a failure here breaks the stream)."""
    if len(data) != HEADER_SIZE:
        raise ProtocolError("a header is 24 bytes")
    magic, version, msg_type, flags, body_length, request_id = HEADER.unpack(data)
    if magic != MAGIC:
        raise ProtocolError(f"bad magic {magic!r}")
    if version != FRAME_VERSION:
        raise ProtocolError(f"framing version {version}, expected 1")
    if body_length % 8:
        raise ProtocolError(f"body_length {body_length} is not a multiple of 8")
    if HEADER_SIZE + body_length > limits.max_frame_bytes:
        raise ProtocolError(f"frame of {HEADER_SIZE + body_length} bytes exceeds max_frame_bytes {limits.max_frame_bytes}")
    if flags & ~FLAG_FD_ATTACHED:
        raise ProtocolError(f"reserved flag bits set: {flags:#x}")
    return FrameHeader(msg_type, flags, body_length, request_id)


class _Body:
    """Reads fixed fields and padded tail sections of one body, checking every length before use."""

    def __init__(self, data: bytes, name: str):
        self.data = memoryview(data)
        self.pos = 0
        self.name = name

    def take(self, n: int, what: str) -> memoryview:
        if n < 0 or self.pos + n > len(self.data):
            raise ProtocolError(f"{self.name}: truncated body ({what} needs {n} bytes, {len(self.data) - self.pos} left)")
        out = self.data[self.pos:self.pos + n]
        self.pos += n
        return out

    def unpack(self, fmt: str, what: str) -> Tuple[Any, ...]:
        s = struct.Struct("<" + fmt)
        return s.unpack(self.take(s.size, what))

    def fields(self, message: str, version: int = MIN_PROTOCOL_VERSION) -> Dict[str, Any]:
        """The fixed fields of `message` in the layout of `version`, by name (_wire_layout); a reserved
        word that is not 0 is a ProtocolError."""
        values: Dict[str, Any] = {}
        for name, kind in _wire_layout(message, version):
            raw = self.unpack(_WIRE_FORMATS[kind], name)
            if kind == "reserved":
                if raw[0] != 0:
                    raise ProtocolError(f"{self.name}: {name} is reserved and must be 0")
            else:
                values[name] = raw if kind in ("vec2", "vec3", "mat4") else raw[0]
        return values

    def tail(self, n: int, what: str) -> memoryview:
        out = self.take(n, what)
        pad = self.take(-self.pos % 8, what + " padding")
        if any(pad):
            raise ProtocolError(f"{self.name}: non-zero padding after {what}")
        return out

    def end(self) -> None:
        if self.pos != len(self.data):
            raise ProtocolError(f"{self.name}: {len(self.data) - self.pos} trailing bytes")


def _fixed_body(data: bytes, message: str) -> Dict[str, Any]:
    """The fields of a body that is only `message`'s fixed fields (event, resources, pong, mesh_uploaded):
    read by name, with nothing after them. Those decoders differ only in what they check and build from
    the fields, so the reading is written once."""
    b = _Body(data, message)
    values = b.fields(message)
    b.end()
    return values


def _utf8(raw: memoryview, what: str) -> str:
    try:
        return bytes(raw).decode("utf-8")
    except UnicodeDecodeError as e:
        raise ProtocolError(f"{what} is not UTF-8: {e}") from None


def _check_count(value: int, limit: int, what: str) -> None:
    if value > limit:
        raise ProtocolError(f"{what} {value} exceeds the limit {limit}")


_UV_VERTEX = struct.Struct("<3f3f2f3fI")  # 48 bytes
_ATLAS_CELLS = {AtlasLayout.GRID_3X2: (3, 2), AtlasLayout.STRIP_6X1: (6, 1), AtlasLayout.CROSS: (4, 3)}


def decode_hello_reply(body: bytes, limits: Limits = Limits()) -> HelloReply:
    b = _Body(body, "hello_reply")
    version, backend, nm, nf, nd, nb, nlen, reserved = b.unpack("8I", "fixed part")
    announced = Limits(*b.unpack("8I", "limits"))
    if reserved:
        raise ProtocolError("hello_reply: reserved field not 0")
    # The layout follows the reply's own version: version 2 adds two u32 after the limits, one string last.
    requested, reason_len = BackendRequest.AUTO, 0
    if version >= 2:
        requested, reason_len = b.unpack("2I", "version 2 fields")
        if requested >= len(BackendRequest):
            raise ProtocolError(f"hello_reply: requested_backend {requested} is not a known value")
        _check_count(reason_len, limits.max_string_bytes, "hello_reply.backend_fallback_reason_length")
    for count, cap, what in ((nm, 6, "mode_count"), (nf, 2, "format_count"), (nd, 2, "delivery_count"),
                             (nb, 4, "backend_count"), (nlen, limits.max_string_bytes, "server_description_length")):
        _check_count(count, cap, "hello_reply." + what)
    lists = []
    for count, what in ((nm, "modes"), (nf, "formats"), (nd, "deliveries"), (nb, "backends")):
        lists.append(list(struct.unpack(f"<{count}I", b.tail(4 * count, what))))
    description = _utf8(b.tail(nlen, "server_description"), "server_description")
    reason = _utf8(b.tail(reason_len, "backend_fallback_reason"), "backend_fallback_reason") if version >= 2 else ""
    b.end()
    return HelloReply(version, backend, lists[0], lists[1], lists[2], lists[3], announced, description,
                      BackendRequest(requested), reason)


def decode_frame(body: bytes, flags: int, limits: Limits = Limits(), version: int = 1) -> Frame:
    """`version`: the connection's; a version 2 frame carries the environment generation."""
    b = _Body(body, "frame")
    f = b.fields("frame", version)
    width, height, fmt, delivery, byte_length = f["width"], f["height"], f["format"], f["delivery"], f["byte_length"]
    if not (1 <= width <= limits.max_image_dimension and 1 <= height <= limits.max_image_dimension):
        raise ProtocolError(f"frame: size {width}x{height} outside [1, {limits.max_image_dimension}]")
    _check_count(byte_length, limits.max_frame_bytes, "frame.byte_length")
    if fmt == ImageFormat.RAW_RGBA8 and byte_length != width * height * 4:
        raise ProtocolError(f"frame: raw byte_length {byte_length} is not {width}x{height}x4")
    if (delivery == Delivery.MEMFD) != bool(flags & FLAG_FD_ATTACHED):
        raise ProtocolError("frame: FD_ATTACHED must be set exactly for memfd delivery")
    frame = Frame(width, height, f["mode"], fmt, delivery, byte_length, f["sequence"], f["queue_ns"], f["uv_ns"],
                  f["render_ns"], f["readback_ns"], f["encode_ns"],
                  environment_generation=f.get("environment_generation"))
    if delivery == Delivery.INLINE:
        frame.data = bytes(b.tail(byte_length, "image"))
    elif delivery != Delivery.MEMFD:
        raise ProtocolError(f"frame: delivery {delivery}")
    b.end()
    return frame


def decode_uv_buffer(body: bytes, limits: Limits = Limits(), version: int = 1) -> UvBuffer:
    b = _Body(body, "uv_buffer")
    head = b.fields("uv_buffer", version)
    nv, ni, layout = head["vertex_count"], head["index_count"], head["atlas_layout"]
    face_size, gutter = head["face_size"], head["gutter"]
    aw, ah = head["atlas_width"], head["atlas_height"]
    faces = [(head[f"faces[{i}].first_index"], head[f"faces[{i}].index_count"]) for i in range(6)]
    _check_count(nv, limits.max_uv_vertices, "uv_buffer.vertex_count")
    _check_count(ni, limits.max_uv_indices, "uv_buffer.index_count")
    if ni % 3:
        raise ProtocolError("uv_buffer: index_count is not a multiple of 3")
    cells = _ATLAS_CELLS.get(layout)
    if cells is None or (aw, ah) != (cells[0] * (face_size + 2 * gutter), cells[1] * (face_size + 2 * gutter)):
        raise ProtocolError("uv_buffer: atlas size does not match layout, face_size and gutter")
    vertex_bytes = b.tail(nv * _UV_VERTEX.size, "vertices")  # the count is bounded above: no overflow
    indices = array.array("I")
    indices.frombytes(b.tail(ni * 4, "indices"))
    b.end()
    if sys.byteorder != "little":
        indices.byteswap()
    first = 0
    for f, (start, count) in enumerate(faces):
        if start != first or count % 3:
            raise ProtocolError(f"uv_buffer: face {f} range ({start}, {count}) does not follow the previous one")
        first += count
    if first != ni:
        raise ProtocolError("uv_buffer: face ranges do not sum to index_count")
    if ni and max(indices) >= nv:
        raise ProtocolError("uv_buffer: an index names no vertex")
    vertices = []
    for v in _UV_VERTEX.iter_unpack(vertex_bytes):
        if v[11] > 5:
            raise ProtocolError("uv_buffer: a vertex's face is not 0..5")
        vertices.append(UvVertex((v[0], v[1], v[2]), (v[3], v[4], v[5]), (v[6], v[7]), (v[8], v[9], v[10]), v[11]))
    return UvBuffer(head["uv_kind"], layout, face_size, gutter, aw, ah, faces, head["triangles_in"], head["culled"],
                    head["clipped"], head["subdivided"], head["triangles_out"], head["generate_ns"], vertices, indices,
                    head.get("environment_generation"))


def decode_atlas(body: bytes, flags: int, limits: Limits = Limits()) -> Atlas:
    b = _Body(body, "atlas")
    f = b.fields("atlas")
    width, height, layout, face_size, gutter = f["width"], f["height"], f["atlas_layout"], f["face_size"], f["gutter"]
    fmt, delivery, level = f["format"], f["delivery"], f["level"]
    if not 1 <= gutter <= min(64, face_size):
        raise ProtocolError(f"atlas: gutter {gutter} is outside [1, min(64, face_size {face_size})]")
    if level >= atlas_level_count(face_size, gutter):
        raise ProtocolError(f"atlas: level {level} is not one of the {atlas_level_count(face_size, gutter)} levels "
                            f"of face size {face_size} and gutter {gutter}")
    cells = _ATLAS_CELLS.get(layout)
    cell = (face_size >> level) + 2 * (gutter >> level)
    if cells is None or (width, height) != (cells[0] * cell, cells[1] * cell):
        raise ProtocolError("atlas: size does not match layout, face_size, gutter and level")
    atlas = Atlas(width, height, layout, face_size, gutter, fmt, delivery, level, f["byte_length"],
                  f["environment_generation"], f["sequence"], f["encode_ns"])
    _check_count(atlas.byte_length, limits.max_frame_bytes, "atlas.byte_length")
    if fmt == ImageFormat.RAW_RGBA8 and atlas.byte_length != width * height * 4:
        raise ProtocolError(f"atlas: raw byte_length {atlas.byte_length} is not {width}x{height}x4")
    if (delivery == Delivery.MEMFD) != bool(flags & FLAG_FD_ATTACHED):
        raise ProtocolError("atlas: FD_ATTACHED must be set exactly for memfd delivery")
    if delivery == Delivery.INLINE:
        atlas.data = bytes(b.tail(atlas.byte_length, "image"))
    elif delivery != Delivery.MEMFD:
        raise ProtocolError(f"atlas: delivery {delivery}")
    b.end()
    return atlas


def decode_event(body: bytes) -> Event:
    f = _fixed_body(body, "event")
    if f["kind"] > EventKind.SHUTTING_DOWN:
        raise ProtocolError(f"event: kind {f['kind']}")
    return Event(f["kind"], f["faces"], f["generation"])


def decode_error(body: bytes, limits: Limits = Limits()) -> Tuple[int, int, str]:
    b = _Body(body, "error")
    f = b.fields("error")
    _check_count(f["message_length"], limits.max_string_bytes, "error.message_length")
    message = _utf8(b.tail(f["message_length"], "message"), "error.message")
    b.end()
    return f["code"], f["failed_type"], message


STATS_NAME_BYTES = 32  # version 3: a counter's name, NUL-padded
MAX_STATS_COUNTERS = 256


def decode_stats(body: bytes, version: int = 1) -> Dict[str, int]:
    """Versions 1 and 2: the thirteen STATS_FIELDS. Version 3: every counter the daemon sent, by name
    (SPEC.md §5.10), so counters this package does not know are kept too."""
    b = _Body(body, "stats")
    if version < 3:
        values = b.unpack("13Q", "counters")
        b.end()
        return dict(zip(STATS_FIELDS, values))
    count, reserved = b.unpack("2I", "count")
    if reserved != 0 or not len(STATS_FIELDS) <= count <= MAX_STATS_COUNTERS:
        raise ProtocolError(f"stats: count {count} or its reserved word {reserved} is out of range")
    counters: Dict[str, int] = {}
    for i in range(count):
        (raw, value) = b.unpack(f"{STATS_NAME_BYTES}sQ", "counter")
        name_bytes, _, padding = raw.partition(b"\0")
        name = name_bytes.decode("ascii", "replace")
        if not name or padding.strip(b"\0") or not name[0].islower() or \
                any(not (ch.islower() or ch.isdigit() or ch == "_") for ch in name) or name in counters:
            raise ProtocolError(f"stats: counters[{i}] has a bad or repeated name {raw!r}")
        if i < len(STATS_FIELDS) and name != STATS_FIELDS[i]:
            raise ProtocolError(f"stats: counters[{i}] is {name!r}, not {STATS_FIELDS[i]!r}")
        counters[name] = int(value)
    b.end()
    return counters


def decode_resources(body: bytes) -> Resources:
    return Resources(**_fixed_body(body, "resources"))


def _decode_pong(body: bytes) -> int:
    return int(_fixed_body(body, "pong")["payload"])


def _decode_mesh_id(body: bytes) -> Tuple[int, int]:
    f = _fixed_body(body, "mesh_uploaded")
    index, generation = f["index"], f["generation"]
    if generation == 0:
        raise ProtocolError("mesh_uploaded: generation 0")
    return index, generation
