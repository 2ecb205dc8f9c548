"""A client of envmapd, the environment-mapping render daemon, in one module and its generated table of
the wire's fields (_wire_schema.json, package data; standard library only; typed throughout and shipped
with py.typed, so mypy --strict checks the programs that use it).

It implements protocol/SPEC.md (versions 1 and 2) by itself: framing, every request the daemon takes and
every reply it sends, with the lengths and counts of each reply checked against limits before use.

    with envmapd_client.Client.connect_unix("/run/envmapd/envmapd.sock") as c:
        c.hello("my-script")
        frame = c.render(Render(width=320, height=240, image_format=ImageFormat.PNG))
        open("out.png", "wb").write(frame.data)

Errors: a DaemonError carries the daemon's code and message exactly as it sent them (the connection stays
usable); ProtocolError means the daemon's bytes broke the spec, ConnectionClosed that the stream ended,
and socket.timeout / TimeoutError that no answer came in time. After anything but a DaemonError the
client is closed, since the stream can no longer be trusted to be at a frame boundary.

Versions: hello offers 1..3 unless the Client was made with other min_version / max_version (1, 1 makes
a version 1 client). The version 2 calls (release_frame, resources, keep_mesh) on a session that settled
on version 1 raise VersionError and send nothing, as does a quality (Render.quality, GetUvs.quality) on a
session older than version 3. On a version 2 session, memfd frames count against the
daemon's per-connection bound until released (SPEC.md §6.1): close frame.data, then
release_frame(frame.sequence).
"""

from __future__ import annotations

import array
import collections
import dataclasses
import enum
import fcntl
import importlib.resources
import json
import mmap
import os
import socket
import struct
import sys
import time
from typing import Any, Callable, Deque, Dict, List, Mapping, Optional, Sequence, Tuple, Union

MIN_PROTOCOL_VERSION = 1
# version 2: v1 plus release_frame, get_resources, keep_mesh, get_atlas, events; version 3: render and
# get_uvs carry the request's quality (SPEC.md §8)
MAX_PROTOCOL_VERSION = 3
PROTOCOL_VERSION = MAX_PROTOCOL_VERSION  # the newest this module speaks
MAGIC = b"EMAP"
FRAME_VERSION = 1
HEADER = struct.Struct("<4sHHIIQ")  # magic, framing version, type, flags, body_length, request_id
HEADER_SIZE = HEADER.size  # 24
FLAG_FD_ATTACHED = 1
REPLY_BIT = 0x8000


class MessageType(enum.IntEnum):
    HELLO = 0x0001
    SELECT_SCENE = 0x0002
    UPLOAD_MESH = 0x0003
    UPLOAD_ENVIRONMENT = 0x0004
    RENDER = 0x0005
    GET_UVS = 0x0006
    GET_STATS = 0x0007
    PING = 0x0008
    RELEASE_MESH = 0x0009
    RELEASE_FRAME = 0x000A  # v2
    GET_RESOURCES = 0x000B  # v2
    KEEP_MESH = 0x000C  # v2
    GET_ATLAS = 0x000D  # v2
    SUBSCRIBE = 0x000E  # v2
    ACK = 0x8000
    HELLO_REPLY = 0x8001
    MESH_UPLOADED = 0x8003
    FRAME = 0x8005
    UV_BUFFER = 0x8006
    STATS = 0x8007
    PONG = 0x8008
    RESOURCES = 0x800B  # v2
    ATLAS = 0x800D  # v2
    EVENT = 0x8010  # v2: pushed with request id 0
    ERROR = 0x80FF


# The protocol version that added each message type; a session of an older version does not have it
# (SPEC.md §8). Tests compare this and MessageType with the C++ library's protocol/message_table.h.
_VERSION_2_TYPES = (
    MessageType.RELEASE_FRAME, MessageType.GET_RESOURCES, MessageType.KEEP_MESH, MessageType.GET_ATLAS,
    MessageType.SUBSCRIBE, MessageType.RESOURCES, MessageType.ATLAS, MessageType.EVENT,
)
FIRST_VERSION: Dict[MessageType, int] = {t: 2 if t in _VERSION_2_TYPES else 1 for t in MessageType}


class ErrorCode(enum.IntEnum):
    BAD_MAGIC = 1
    UNSUPPORTED_FRAME_VERSION = 2
    FRAME_TOO_LARGE = 3
    MISALIGNED_BODY_LENGTH = 4
    UNKNOWN_MESSAGE_TYPE = 16
    WRONG_DIRECTION = 17
    TRUNCATED_BODY = 18
    TRAILING_BYTES = 19
    INVALID_FLAGS = 20
    INVALID_FIELD = 21
    NON_FINITE_FLOAT = 22
    LIMIT_EXCEEDED = 23
    INVALID_REQUEST_ID = 24
    UNSUPPORTED_VERSION = 32
    HELLO_REQUIRED = 33
    HELLO_REPEATED = 34
    UNKNOWN_MESH_ID = 35
    STALE_MESH_ID = 36
    UNSUPPORTED_MODE = 37
    UNSUPPORTED_FORMAT = 38
    UNSUPPORTED_DELIVERY = 39
    IMAGE_DECODE_FAILED = 40
    NOT_READY = 41
    BUSY = 42
    SUPERSEDED = 43
    SHUTTING_DOWN = 44
    OVER_BUDGET = 45  # v2 (a v1 connection gets BUSY)
    NOT_OWNER = 46  # v2 (a v1 connection gets UNKNOWN_MESH_ID)
    TIMED_OUT = 47  # v2, request id 0, then the daemon closes (v1: HELLO_REQUIRED or BUSY)
    INTERNAL = 63


class RenderMode(enum.IntEnum):
    ATLAS = 0
    ATLAS_PROJ = 1
    CUBEMAP_VERTEX = 2
    CUBEMAP_PIXEL = 3
    SPHEREMAP = 4
    RAYTRACE = 5


class ImageFormat(enum.IntEnum):
    RAW_RGBA8 = 0
    PNG = 1
    RADIANCE_HDR = 2  # version 2, upload_environment only: a whole Radiance .hdr file
    OPENEXR = 3       # version 2, upload_environment only: a whole OpenEXR file


class Delivery(enum.IntEnum):
    INLINE = 0
    MEMFD = 1


class TextureFilter(enum.IntEnum):
    """Version 3 (SPEC.md §5.6)."""

    DEFAULT = 0    # the daemon's --mipmaps setting
    BILINEAR = 1
    TRILINEAR = 2  # needs a daemon started with --mipmaps


QUALITY_EXACT_POSE = 1 << 0           # render: draw this pose even where it is the kiosk's default pose
QUALITY_DIRECTION_ERROR_SET = 1 << 1  # max_direction_error replaces the daemon's --max-direction-error


@dataclasses.dataclass
class RenderQuality:
    """Version 3's render fields (SPEC.md §5.6); the defaults leave everything to the daemon."""

    flags: int = 0
    max_direction_error: float = 0.0  # texels of a face; needs QUALITY_DIRECTION_ERROR_SET in flags
    texture_filter: int = TextureFilter.DEFAULT
    reference_samples: int = 0        # raytrace: N x N rays per pixel (0, 1: one)

    @staticmethod
    def refined(max_direction_error: float, **kwargs: Any) -> "RenderQuality":
        """Refinement to this bound (0: off), whatever the daemon's setting."""
        flags = kwargs.pop("flags", 0) | QUALITY_DIRECTION_ERROR_SET
        return RenderQuality(flags=flags, max_direction_error=max_direction_error, **kwargs)


@dataclasses.dataclass
class UvQuality:
    """Version 3's get_uvs fields (SPEC.md §5.8)."""

    flags: int = 0
    max_direction_error: float = 0.0


class Backend(enum.IntEnum):
    EGL_DEVICE = 0
    EGL_GBM = 1
    EGL_SURFACELESS = 2
    OSMESA = 3


class BackendRequest(enum.IntEnum):
    """What the daemon's configuration asked for (hello_reply, version 2): Backend's values, auto, none."""

    EGL_DEVICE = 0
    EGL_GBM = 1
    EGL_SURFACELESS = 2
    OSMESA = 3
    AUTO = 4
    NONE = 5


class ObjectKind(enum.IntEnum):
    UV_SPHERE = 0
    ICOSPHERE = 1
    TORUS = 2
    SMOOTH_CUBE = 3
    UPLOADED_MESH = 4


class RoomKind(enum.IntEnum):
    NONE = 0
    BUILTIN_ROOM = 1


class UvKind(enum.IntEnum):
    AFFINE = 0
    PROJECTIVE = 1
    BOTH = 2


class AtlasLayout(enum.IntEnum):
    GRID_3X2 = 0
    STRIP_6X1 = 1
    CROSS = 2


class EnvironmentLayout(enum.IntEnum):
    SIX_FACES = 0
    GRID_3X2 = 1
    STRIP_6X1 = 2
    CROSS = 3


# ---- Errors ---------------------------------------------------------------------------------------


class EnvmapdError(Exception):
    """Base of every error this module raises on its own."""


class DaemonError(EnvmapdError):
    """The daemon answered with an error message: code and message exactly as it sent them."""

    def __init__(self, code: int, failed_type: int, message: str, request_id: int):
        self.code = code
        self.failed_type = failed_type
        self.message = message
        self.request_id = request_id
        try:
            name = ErrorCode(code).name.lower()
        except ValueError:
            name = "unknown"
        self.code_name = name
        super().__init__(f"daemon error {code} ({name}): {message}")


class ProtocolError(EnvmapdError):
    """Bytes from the daemon that break SPEC.md."""


class ConnectionClosed(EnvmapdError):
    """The daemon closed the connection."""


class UsageError(EnvmapdError):
    """A call this client refuses by itself, sending nothing: the connection stays usable."""


class VersionError(EnvmapdError):
    """A version 2 call on a session that settled on version 1: nothing was sent, the client stays open."""


# ---- Limits ---------------------------------------------------------------------------------------


@dataclasses.dataclass
class Limits:
    """SPEC.md §4. Replies are checked against these before anything is allocated for them."""

    max_frame_bytes: int = 512 << 20
    max_string_bytes: int = 4096
    max_image_dimension: int = 8192
    max_mesh_vertices: int = 1 << 23
    max_mesh_indices: int = 3 << 24
    max_scene_triangles: int = 1 << 25
    max_uv_vertices: int = 1 << 23
    max_uv_indices: int = 3 << 24

    def as_tuple(self) -> Tuple[int, ...]:
        return dataclasses.astuple(self)


# ---- Encoding -------------------------------------------------------------------------------------


def _pad8(data: bytes) -> bytes:
    return data + b"\0" * (-len(data) % 8)


def encode_frame(msg_type: int, request_id: int, body: bytes, flags: int = 0) -> bytes:
    """One whole frame: the 24-byte header, then the body (already a multiple of 8)."""
    if len(body) % 8:
        raise ValueError("a body is a multiple of 8 bytes")
    return HEADER.pack(MAGIC, FRAME_VERSION, msg_type, flags, len(body), request_id) + body


def _mat4_values(m: Optional[Sequence[float]]) -> Sequence[float]:
    """Sixteen floats in column-major order; None is the identity."""
    if m is None:
        m = (1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1)
    if len(m) != 16:
        raise ValueError("a mat4 has sixteen components")
    return m


# The struct codes of the wire types (SPEC.md §2); a vector is a tuple of floats.
_WIRE_FORMATS = {"u32": "I", "reserved": "I", "u64": "Q", "f32": "f", "bool": "I", "enum": "I", "vec2": "2f",
                 "vec3": "3f", "mat4": "16f"}


def _load_wire_schema() -> Dict[str, Tuple[Tuple[str, str, int, int], ...]]:
    """Each message's fixed fields in wire order, (name, type, offset, since), from _wire_schema.json:
    envmap_protocol_dump --wire-schema writes it from the C++ codec's schema. A table two languages share
    is data, so it is JSON rather than generated Python; importlib.resources finds it wherever the package
    is installed (it ships as package data)."""
    text = importlib.resources.files(__name__).joinpath("_wire_schema.json").read_text(encoding="utf-8")
    return {message: tuple((f["name"], f["type"], f["offset"], f["since"]) for f in fields)
            for message, fields in json.loads(text)["messages"].items()}


_WIRE_FIELDS = _load_wire_schema()


def _wire_layout(message: str, version: int) -> List[Tuple[str, str]]:
    """The fixed fields (name, type) of `message` in the layout of protocol `version`, from the C++ codec's
    schema (_wire_schema.json): the one description of them both encoders and decoders read."""
    return [(name, kind) for name, kind, _, since in _WIRE_FIELDS[message] if since <= version]


def _pack_fields(message: str, values: Mapping[str, Any], version: int = MIN_PROTOCOL_VERSION) -> bytes:
    """The fixed fields of `message`, each from values[name] (a sequence for a vector); reserved words 0."""
    out = []
    for name, kind in _wire_layout(message, version):
        fmt = "<" + _WIRE_FORMATS[kind]
        if kind != "reserved" and name not in values:
            raise ValueError(f"{message}: no value for its field {name} (a field this module does not fill)")
        if kind == "reserved":
            out.append(struct.pack(fmt, 0))
        elif kind in ("vec2", "vec3", "mat4"):
            v = values[name]
            if len(v) != struct.calcsize(fmt) // 4:
                raise ValueError(f"{message}.{name}: a {kind} has {struct.calcsize(fmt) // 4} components")
            out.append(struct.pack(fmt, *v))
        else:
            out.append(struct.pack(fmt, int(bool(values[name])) if kind == "bool" else values[name]))
    return b"".join(out)


def translation(x: float, y: float, z: float) -> Tuple[float, ...]:
    return (1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, x, y, z, 1)


def encode_hello(request_id: int, client_name: str = "envmapd_client.py",
                 min_version: int = MIN_PROTOCOL_VERSION, max_version: int = MAX_PROTOCOL_VERSION) -> bytes:
    name = client_name.encode("utf-8")
    body = _pack_fields("hello", {"min_version": min_version, "max_version": max_version,
                                  "client_name_length": len(name)}) + _pad8(name)
    return encode_frame(MessageType.HELLO, request_id, body)


@dataclasses.dataclass
class Render:
    """SPEC.md §5.6; the defaults are the C++ library's."""

    eye: Sequence[float] = (0.0, 0.0, 3.0)
    target: Sequence[float] = (0.0, 0.0, 0.0)
    up: Sequence[float] = (0.0, 1.0, 0.0)
    vertical_fov_deg: float = 45.0
    width: int = 640
    height: int = 480
    mode: int = RenderMode.ATLAS_PROJ
    box_projection: bool = False
    image_format: int = ImageFormat.RAW_RGBA8
    delivery: int = Delivery.INLINE
    quality: Optional[RenderQuality] = None  # set: the version 3 layout


def encode_render(request_id: int, r: Render) -> bytes:
    """The version 1 and 2 layout without r.quality; with it, the version 3 layout (SPEC.md §5.6)."""
    fields: Dict[str, Any] = dict(eye=r.eye, target=r.target, up=r.up, vertical_fov_deg=r.vertical_fov_deg,
                                  width=r.width, height=r.height, mode=r.mode, box_projection=r.box_projection,
                                  format=r.image_format, delivery=r.delivery)
    if r.quality is not None:
        q = r.quality
        fields.update(quality_flags=q.flags, max_direction_error=q.max_direction_error,
                      texture_filter=q.texture_filter, reference_samples=q.reference_samples)
    body = _pack_fields("render", fields, 3 if r.quality is not None else 1)
    return encode_frame(MessageType.RENDER, request_id, body)


@dataclasses.dataclass
class GetUvs:
    """SPEC.md §5.8."""

    eye: Sequence[float] = (0.0, 0.0, 3.0)
    cull_backfaces: bool = True
    object_transform: Optional[Sequence[float]] = None  # None: identity
    uv_kind: int = UvKind.BOTH
    atlas_layout: int = AtlasLayout.GRID_3X2
    face_size: int = 512
    gutter: int = 2
    quality: Optional[UvQuality] = None  # set: the version 3 layout


def encode_get_uvs(request_id: int, g: GetUvs) -> bytes:
    """The version 1 and 2 layout without g.quality; with it, the version 3 layout (SPEC.md §5.8)."""
    fields: Dict[str, Any] = dict(eye=g.eye, cull_backfaces=g.cull_backfaces,
                                  object_transform=_mat4_values(g.object_transform), uv_kind=g.uv_kind,
                                  atlas_layout=g.atlas_layout, face_size=g.face_size, gutter=g.gutter)
    if g.quality is not None:
        fields.update(quality_flags=g.quality.flags, max_direction_error=g.quality.max_direction_error)
    body = _pack_fields("get_uvs", fields, 3 if g.quality is not None else 1)
    return encode_frame(MessageType.GET_UVS, request_id, body)


def encode_select_scene(request_id: int, object_kind: int, params: Sequence[Union[int, float]],
                        room: int = RoomKind.BUILTIN_ROOM, room_half_size: float = 4.0,
                        object_transform: Optional[Sequence[float]] = None) -> bytes:
    """params: the four words of SPEC.md §5.2's table; ints are packed as u32, floats as f32."""
    if len(params) > 4:
        raise ValueError("at most four parameters")
    words = list(params) + [0] * (4 - len(params))
    # Each word as the u32 the wire carries: a float's binary32 bits.
    fields: Dict[str, Any] = {f"params[{i}]": struct.unpack("<I", struct.pack("<f", w))[0] if isinstance(w, float)
                              else w for i, w in enumerate(words)}
    if room == RoomKind.NONE:
        room_half_size = 0.0
    fields.update(object_kind=object_kind, room=room, room_half_size=room_half_size,
                  object_transform=_mat4_values(object_transform))
    return encode_frame(MessageType.SELECT_SCENE, request_id, _pack_fields("select_scene", fields))


def encode_upload_mesh(request_id: int, positions: Sequence[Sequence[float]], normals: Sequence[Sequence[float]],
                       indices: Sequence[int]) -> bytes:
    if len(positions) != len(normals):
        raise ValueError("one normal per position")
    pos = array.array("f", (c for p in positions for c in p))
    nrm = array.array("f", (c for n in normals for c in n))
    idx = array.array("I", indices)
    if idx.itemsize != 4:
        raise RuntimeError("this platform's unsigned int is not 32 bits")
    if sys.byteorder != "little":
        for a in (pos, nrm):
            a.byteswap()
        idx.byteswap()
    body = (struct.pack("<2I", len(positions), len(indices)) + _pad8(pos.tobytes()) + _pad8(nrm.tobytes()) +
            _pad8(idx.tobytes()))
    return encode_frame(MessageType.UPLOAD_MESH, request_id, body)


@dataclasses.dataclass
class EnvironmentImage:
    image_format: int
    width: int
    height: int
    data: bytes


def png_size(data: bytes) -> Tuple[int, int]:
    """Width and height from a PNG's IHDR, without decoding (the daemon decodes)."""
    if len(data) < 24 or data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        raise ValueError("not a PNG file")
    width, height = struct.unpack(">II", data[16:24])
    return int(width), int(height)


def encode_upload_environment(request_id: int, layout: int, images: Sequence[EnvironmentImage],
                              exposure_stops: Optional[float] = None) -> bytes:
    """The version 1 layout without exposure_stops; with it, the version 2 layout (SPEC.md §5.5), which a
    version 2 session needs and which alone can carry the HDR formats."""
    fixed = struct.pack("<2I", layout, len(images))
    if exposure_stops is not None:
        fixed += struct.pack("<fI", exposure_stops, 0)
    for im in images:
        fixed += struct.pack("<4I", im.image_format, im.width, im.height, len(im.data))
    body = _pad8(fixed) + b"".join(_pad8(bytes(im.data)) for im in images)
    return encode_frame(MessageType.UPLOAD_ENVIRONMENT, request_id, body)


def encode_get_stats(request_id: int) -> bytes:
    return encode_frame(MessageType.GET_STATS, request_id, b"")


def encode_ping(request_id: int, payload: int) -> bytes:
    return encode_frame(MessageType.PING, request_id, _pack_fields("ping", {"payload": payload}))


def encode_release_mesh(request_id: int, index: int, generation: int) -> bytes:
    return encode_frame(MessageType.RELEASE_MESH, request_id,
                        _pack_fields("release_mesh", {"index": index, "generation": generation}))


def encode_release_frame(request_id: int, sequence: int) -> bytes:
    """v2: the memfd frame of `sequence` is unmapped and closed here (SPEC.md §5.14)."""
    return encode_frame(MessageType.RELEASE_FRAME, request_id, _pack_fields("release_frame", {"sequence": sequence}))


def encode_get_resources(request_id: int) -> bytes:
    return encode_frame(MessageType.GET_RESOURCES, request_id, b"")


MAX_ATLAS_LEVEL = 6  # the largest gutter, 64, halves 6 times (SPEC.md §5.17)


def encode_get_atlas(request_id: int, image_format: int = 1, delivery: int = 0, level: int = 0) -> bytes:
    """v2: the daemon's atlas, or its mip `level` (faces and gutter halved `level` times, SPEC.md §5.17)."""
    if not 0 <= level <= MAX_ATLAS_LEVEL:
        raise ValueError(f"atlas level {level} is outside [0, {MAX_ATLAS_LEVEL}]")
    return encode_frame(MessageType.GET_ATLAS, request_id,
                        _pack_fields("get_atlas", {"format": image_format, "delivery": delivery, "level": level}))


def atlas_level_count(face_size: int, gutter: int) -> int:
    """How many mip levels an atlas of these level-0 sizes has: level k exists while 2^k divides both
    and the gutter keeps at least one texel (SPEC.md §5.17)."""
    if face_size <= 0 or gutter <= 0:
        return 0
    levels = 1
    while levels <= MAX_ATLAS_LEVEL:
        d = 1 << levels
        if face_size % d or gutter % d or gutter // d < 1:
            break
        levels += 1
    return levels


def encode_subscribe(request_id: int, events: int) -> bytes:
    return encode_frame(MessageType.SUBSCRIBE, request_id, _pack_fields("subscribe", {"events": events}))


def encode_keep_mesh(request_id: int, index: int, generation: int) -> bytes:
    """v2: let a mesh this connection uploaded outlive it (SPEC.md §5.15)."""
    return encode_frame(MessageType.KEEP_MESH, request_id,
                        _pack_fields("keep_mesh", {"index": index, "generation": generation}))


# ---- Decoding -------------------------------------------------------------------------------------


@dataclasses.dataclass
class FrameHeader:
    msg_type: int
    flags: int
    body_length: int
    request_id: int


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


@dataclasses.dataclass
class HelloReply:
    version: int
    active_backend: int
    modes: List[int]
    formats: List[int]
    deliveries: List[int]
    backends: List[int]
    limits: Limits
    server_description: str
    # Version 2 (SPEC.md §5.12): what was asked for, and why active_backend is another one ("": no fallback).
    requested_backend: int = BackendRequest.AUTO
    backend_fallback_reason: str = ""


@dataclasses.dataclass
class Frame:
    width: int
    height: int
    mode: int
    image_format: int
    delivery: int
    byte_length: int
    sequence: int
    queue_ns: int
    uv_ns: int
    render_ns: int
    readback_ns: int
    encode_ns: int
    data: Union[bytes, mmap.mmap, None] = None  # inline bytes, or the mapped memfd
    environment_generation: Optional[int] = None  # version 2 only (SPEC.md §5.7)

    def save(self, path: str) -> None:
        """Writes the image as it came (a PNG file, or raw RGBA8 rows) to `path`."""
        _save_image(self.data, path)


@dataclasses.dataclass
class UvVertex:
    position: Tuple[float, float, float]
    normal: Tuple[float, float, float]
    uv: Tuple[float, float]
    uvq: Tuple[float, float, float]
    face: int


@dataclasses.dataclass
class UvBuffer:
    uv_kind: int
    atlas_layout: int
    face_size: int
    gutter: int
    atlas_width: int
    atlas_height: int
    faces: List[Tuple[int, int]]  # (first_index, index_count) per face
    triangles_in: int
    culled: int
    clipped: int
    subdivided: int
    triangles_out: int
    generate_ns: int
    vertices: List[UvVertex]
    indices: array.array[int]
    environment_generation: Optional[int] = None  # version 2 only (SPEC.md §5.9)


class EventKind(enum.IntEnum):
    ENVIRONMENT_CHANGED = 0
    SCENE_CHANGED = 1
    SHUTTING_DOWN = 2


ALL_EVENTS = 0b111  # subscribe mask: bit k = EventKind k


@dataclasses.dataclass
class Event:
    """A pushed event (SPEC.md §5.19, version 2)."""

    kind: int
    faces: int  # environment_changed: bit f = face f changed
    generation: int


@dataclasses.dataclass
class Atlas:
    """The reply to get_atlas (SPEC.md §5.17, version 2). width and height are the image's (the
    level's); face_size and gutter are level 0's, what get_uvs names."""

    width: int
    height: int
    atlas_layout: int
    face_size: int
    gutter: int
    image_format: int
    delivery: int
    level: int
    byte_length: int
    environment_generation: int
    sequence: int  # memfd: what release_frame names it by
    encode_ns: int
    data: Union[bytes, mmap.mmap, None] = None

    def save(self, path: str) -> None:
        """Writes the image as it came (a PNG file, or raw RGBA8 rows) to `path`."""
        _save_image(self.data, path)


def _save_image(data: Union[bytes, mmap.mmap, None], path: str) -> None:
    if data is None:
        raise ValueError("no image: a memfd reply that was never mapped")
    with open(path, "wb") as f:
        f.write(data)


@dataclasses.dataclass
class Resources:
    """The reply to get_resources (SPEC.md §5.16, version 2): fields in wire order, u64s then u32s."""

    memory_budget: int
    memory_used: int
    memory_peak: int
    meshes_bytes: int
    scene_bytes: int
    input_bytes: int
    output_bytes: int
    memfd_bytes: int
    work_bytes: int
    over_budget_refusals: int
    jobs_cancelled: int
    clients_connected: int
    max_clients: int
    peer_connections: int
    max_connections_per_peer: int
    connection_meshes: int
    max_meshes_per_peer: int
    memfd_frames_in_flight: int
    max_memfd_frames: int
    hello_timeout_ms: int
    idle_timeout_ms: int  # 0: no idle timeout


RESOURCES_FIELDS = tuple(f.name for f in dataclasses.fields(Resources))

STATS_FIELDS = ("uptime_ns", "clients_connected", "clients_total", "requests_total", "message_errors",
                "framing_errors", "frames_rendered", "frames_superseded", "uv_buffers_generated", "uv_cache_hits",
                "meshes_live", "bytes_received", "bytes_sent")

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
    (SPEC.md §5.10), so counters this module does not know are kept too."""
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


# ---- The connection -------------------------------------------------------------------------------


SYSTEM_SOCKET_PATH = "/run/envmapd/envmapd.sock"  # envmapd.socket's ListenStream


def default_socket_path() -> str:
    """The daemon's default: $XDG_RUNTIME_DIR/envmapd.sock, else /run/envmapd/envmapd.sock."""
    runtime = os.environ.get("XDG_RUNTIME_DIR")
    return os.path.join(runtime, "envmapd.sock") if runtime else SYSTEM_SOCKET_PATH


def default_socket_paths() -> List[str]:
    """Where a client looks without a path, in order: the user's daemon ($XDG_RUNTIME_DIR/envmapd.sock,
    when set), then the system service's socket (a desktop session sets XDG_RUNTIME_DIR even where
    the daemon is the system service)."""
    runtime = os.environ.get("XDG_RUNTIME_DIR")
    return ([os.path.join(runtime, "envmapd.sock")] if runtime else []) + [SYSTEM_SOCKET_PATH]


def _map_sealed_memfd(fd: int, size: int) -> mmap.mmap:
    """Checks the seals of SPEC.md §6 and the size, maps read-only, closes the fd in every case."""
    try:
        needed = fcntl.F_SEAL_SHRINK | fcntl.F_SEAL_GROW | fcntl.F_SEAL_WRITE
        try:
            seals = fcntl.fcntl(fd, fcntl.F_GET_SEALS)
        except OSError as e:
            raise ProtocolError(f"memfd frame: not a sealable memfd ({e})") from None
        if seals & needed != needed:
            raise ProtocolError("memfd frame: not sealed against shrink, grow and write")
        if os.fstat(fd).st_size < size:
            raise ProtocolError("memfd frame: the fd is smaller than byte_length")
        if size == 0:
            raise ProtocolError("memfd frame: an empty image")
        return mmap.mmap(fd, size, flags=mmap.MAP_SHARED, prot=mmap.PROT_READ)
    finally:
        os.close(fd)


MAX_RENDERS_AHEAD = 4  # renders sent with send_render and not yet taken (libenvmapd-client's too)


class Client:
    """A blocking client: one request at a time, each answered before the next is sent; renders only
    may also be sent ahead (send_render) and their frames taken later (take_frame)."""

    def __init__(self, sock: socket.socket, timeout: float = 30.0, limits: Limits = Limits(),
                 min_version: int = MIN_PROTOCOL_VERSION, max_version: int = MAX_PROTOCOL_VERSION):
        if not MIN_PROTOCOL_VERSION <= min_version <= max_version <= MAX_PROTOCOL_VERSION:
            raise ValueError(f"versions {min_version}..{max_version} are not within "
                             f"{MIN_PROTOCOL_VERSION}..{MAX_PROTOCOL_VERSION}")
        self._sock: Optional[socket.socket] = sock
        sock.settimeout(timeout)
        self._fds_allowed = sock.family == socket.AF_UNIX
        self._limits = limits
        self._versions = (min_version, max_version)  # what hello offers
        self._buffer = bytearray()
        self._fds: Deque[int] = collections.deque()  # received, not yet given to a frame (FIFO, §6)
        self._next_id = 1
        # What this connection has moved through the socket: whole frames, headers included (a memfd
        # frame's image travels in the fd, not here). For measuring a thin client's traffic.
        self.bytes_sent = 0
        self.bytes_received = 0
        self.hello_reply: Optional[HelloReply] = None
        self._events: Deque[Event] = collections.deque(maxlen=64)  # pushed, not yet taken
        # Renders sent ahead, by request id: None until their answer is read (header, body, fd).
        self._ahead: Dict[int, Optional[Tuple[FrameHeader, bytes, Optional[int]]]] = {}

    @classmethod
    def connect_unix(cls, path: Optional[str] = None, timeout: float = 30.0, **options: Any) -> "Client":
        """options: limits, min_version, max_version (as the constructor's). Without a path, tries
        default_socket_paths() in order; when none answers, the OSError names each one tried."""
        failures = []
        candidates = [path] if path else default_socket_paths()
        for candidate in candidates:
            sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM | socket.SOCK_CLOEXEC)
            sock.settimeout(timeout)
            try:
                sock.connect(candidate)
            except OSError as e:
                sock.close()
                if len(candidates) == 1:  # one place to look: its own error says it all
                    raise
                failures.append(f"{candidate}: {e.strerror or e}")
                continue
            return cls(sock, timeout, **options)
        raise ConnectionError("no envmapd found (tried the default sockets in order): " + "; ".join(failures))

    @classmethod
    def connect_tcp(cls, host: str, port: int, timeout: float = 30.0, **options: Any) -> "Client":
        sock = socket.create_connection((host, port), timeout=timeout)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return cls(sock, timeout, **options)

    @property
    def version(self) -> int:
        """The protocol version hello settled on; 0 before hello."""
        return self.hello_reply.version if self.hello_reply else 0

    def close(self) -> None:
        while self._fds:
            os.close(self._fds.popleft())
        for answer in self._ahead.values():
            if answer is not None and answer[2] is not None:
                os.close(answer[2])
        self._ahead.clear()
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- requests --

    def hello(self, client_name: str = "envmapd_client.py") -> HelloReply:
        low, high = self._versions
        body, _ = self._call(lambda rid: encode_hello(rid, client_name, low, high), MessageType.HELLO_REPLY)
        reply = decode_hello_reply(body, self._limits)
        if not low <= reply.version <= high:
            self.close()
            raise ProtocolError(f"the daemon chose protocol version {reply.version}, outside {low}..{high}")
        self.hello_reply = reply
        return reply

    def select_scene(self, object_kind: int, params: Sequence[Union[int, float]], room: int = RoomKind.BUILTIN_ROOM,
                     room_half_size: float = 4.0, object_transform: Optional[Sequence[float]] = None) -> None:
        self._call(lambda rid: encode_select_scene(rid, object_kind, params, room, room_half_size, object_transform),
                   MessageType.ACK)

    def upload_mesh(self, positions: Sequence[Sequence[float]], normals: Sequence[Sequence[float]],
                    indices: Sequence[int]) -> Tuple[int, int]:
        body, _ = self._call(lambda rid: encode_upload_mesh(rid, positions, normals, indices), MessageType.MESH_UPLOADED)
        return _decode_mesh_id(body)

    def release_mesh(self, index: int, generation: int) -> None:
        self._call(lambda rid: encode_release_mesh(rid, index, generation), MessageType.ACK)

    def upload_environment(self, layout: int, images: Sequence[EnvironmentImage],
                           exposure_stops: Optional[float] = None) -> None:
        """In the session's layout: version 2 with exposure_stops (0 unless given: stops added to the
        daemon's --env-exposure for HDR images); version 1 cannot carry an exposure or HDR images."""
        hdr = any(im.image_format in (ImageFormat.RADIANCE_HDR, ImageFormat.OPENEXR) for im in images)
        if hdr or exposure_stops is not None:
            self._need_version_2("upload_environment with HDR images or an exposure")
        exposure = (0.0 if exposure_stops is None else exposure_stops) if self.version >= 2 else None
        self._call(lambda rid: encode_upload_environment(rid, layout, images, exposure), MessageType.ACK)

    def render(self, request: Render) -> Frame:
        """In the session's layout: version 3 with request.quality (the daemon's settings when None);
        versions 1 and 2 cannot carry a quality (VersionError)."""
        request = self._session_render(request)
        body, header, fd = self._call_with_fd(lambda rid: encode_render(rid, request), MessageType.FRAME)
        return self._frame_of(body, header, fd)

    def send_render(self, request: Render) -> int:
        """Sends a render without waiting for its frame and returns its request id for take_frame.
        The daemon makes a render's UV buffer while it draws the connection's previous frame (SPEC.md
        §10), so a client that sends its next pose before it takes the current frame gets frames at
        the rate of the GL work, not of the UV pass plus the GL work plus the round trip. The frames
        come in the order the renders were sent. The daemon keeps one render pending per connection
        and one or two in flight: one sent while another is still pending supersedes it (its
        take_frame raises DaemonError, code SUPERSEDED). At most MAX_RENDERS_AHEAD may be
        outstanding (UsageError, nothing sent); other calls meanwhile keep their answers."""
        request = self._session_render(request)
        if len(self._ahead) >= MAX_RENDERS_AHEAD:
            raise UsageError(f"{len(self._ahead)} renders are already sent ahead (MAX_RENDERS_AHEAD = "
                             f"{MAX_RENDERS_AHEAD}): take_frame one first")
        request_id = self._send(lambda rid: encode_render(rid, request))
        self._ahead[request_id] = None
        return request_id

    def take_frame(self, request_id: int) -> Frame:
        """The frame of a render sent with send_render, waiting for it if it has not come yet; the
        daemon's error for it raises DaemonError. Each frame is taken once (UsageError after)."""
        if request_id not in self._ahead:
            raise UsageError(f"no render sent ahead has request id {request_id} (or its frame was taken)")
        answer = self._ahead[request_id]
        if answer is None:
            answer = self._read_answer(request_id)
        del self._ahead[request_id]
        body, header, fd = self._checked(answer[0], answer[1], answer[2], MessageType.FRAME)
        return self._frame_of(body, header, fd)

    def _session_render(self, request: Render) -> Render:
        if request.quality is not None:
            self._need_version(3, "render with a quality")
        elif self.version >= 3:
            request = dataclasses.replace(request, quality=RenderQuality())
        return request

    def _frame_of(self, body: bytes, header: FrameHeader, fd: Optional[int]) -> Frame:
        try:
            frame = decode_frame(body, header.flags, self._limits, self.version)
        except ProtocolError:
            if fd is not None:
                os.close(fd)
            self.close()
            raise
        if frame.delivery == Delivery.MEMFD:
            try:
                if fd is None:  # decode_frame checked FD_ATTACHED, and _read_frame gave it its fd
                    raise ProtocolError("frame: memfd delivery without a file descriptor")
                frame.data = _map_sealed_memfd(fd, frame.byte_length)
            except ProtocolError:
                self.close()
                raise
        return frame

    def get_uvs(self, request: GetUvs) -> UvBuffer:
        """In the session's layout, as render's."""
        if request.quality is not None:
            self._need_version(3, "get_uvs with a quality")
        elif self.version >= 3:
            request = dataclasses.replace(request, quality=UvQuality())
        body, _ = self._call(lambda rid: encode_get_uvs(rid, request), MessageType.UV_BUFFER)
        return decode_uv_buffer(body, self._limits, self.version)

    def stats(self) -> Dict[str, int]:
        body, _ = self._call(encode_get_stats, MessageType.STATS)
        return decode_stats(body, self.version)

    def ping(self, payload: int = 0) -> int:
        body, _ = self._call(lambda rid: encode_ping(rid, payload), MessageType.PONG)
        return _decode_pong(body)

    # -- version 2 --

    def release_frame(self, sequence: int) -> None:
        """Done with the memfd frame of `sequence`: call it after frame.data.close() (SPEC.md §6.1)."""
        self._need_type(MessageType.RELEASE_FRAME)
        self._call(lambda rid: encode_release_frame(rid, sequence), MessageType.ACK)

    def resources(self) -> Resources:
        self._need_type(MessageType.GET_RESOURCES)
        body, _ = self._call(encode_get_resources, MessageType.RESOURCES)
        return decode_resources(body)

    def keep_mesh(self, index: int, generation: int) -> None:
        self._need_type(MessageType.KEEP_MESH)
        self._call(lambda rid: encode_keep_mesh(rid, index, generation), MessageType.ACK)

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
                atlas.data = _map_sealed_memfd(fd, atlas.byte_length)
                fd = None
        except ProtocolError:
            if fd is not None:
                os.close(fd)
            self.close()
            raise
        return atlas

    def subscribe(self, events: int = ALL_EVENTS) -> None:
        """Push these EventKind bits from now on (0: none)."""
        self._need_type(MessageType.SUBSCRIBE)
        self._call(lambda rid: encode_subscribe(rid, events), MessageType.ACK)

    def take_events(self) -> List[Event]:
        """The events received so far (during calls or wait_event), oldest first."""
        out = list(self._events)
        self._events.clear()
        return out

    def wait_event(self, timeout: float) -> Optional[Event]:
        """The next event, waiting at most `timeout` seconds; None when none came."""
        if self._events:
            return self._events.popleft()
        if self._sock is None:
            raise ConnectionClosed("the connection is closed")
        previous = self._sock.gettimeout()
        deadline = time.monotonic() + timeout
        try:
            while not self._events:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._sock.settimeout(left)
                try:
                    header, body, fd = self._read_frame(keep_partial=True)
                except socket.timeout:
                    return None
                if fd is not None:
                    os.close(fd)
        finally:
            if self._sock is not None:
                self._sock.settimeout(previous)
        return self._events.popleft()

    # -- plumbing --

    def _need_version_2(self, what: str) -> None:
        self._need_version(2, what)

    def _need_type(self, message: MessageType) -> None:
        self._need_version(FIRST_VERSION[message], message.name.lower())

    def _need_version(self, version: int, what: str) -> None:
        # An older session would only get unknown_message_type (or a body of the wrong length); before
        # hello the daemon answers hello_required itself.
        if self.hello_reply is not None and self.hello_reply.version < version:
            raise VersionError(f"{what} needs protocol version {version}; the daemon chose version {self.hello_reply.version}")

    def _call(self, encode: Callable[[int], bytes], expected: int) -> Tuple[bytes, FrameHeader]:
        """Sends one request and returns its reply's body and header; a reply that carries an fd is a
        broken daemon here (only frame and atlas do, through _call_with_fd)."""
        body, header, fd = self._call_with_fd(encode, expected)
        if fd is not None:
            os.close(fd)
            self.close()
            raise ProtocolError("a file descriptor came with a message that carries none")
        return body, header

    def _call_with_fd(self, encode: Callable[[int], bytes], expected: int) -> Tuple[bytes, FrameHeader, Optional[int]]:
        request_id = self._send(encode)
        header, body, fd = self._read_answer(request_id)
        return self._checked(header, body, fd, expected)

    def _send(self, encode: Callable[[int], bytes]) -> int:
        """Sends one request under the next id and returns the id."""
        if self._sock is None:
            raise ConnectionClosed("the connection is closed")
        request_id = self._next_id
        self._next_id += 1
        try:
            request = encode(request_id)
            self._sock.sendall(request)
            self.bytes_sent += len(request)
        except (OSError, EnvmapdError):
            self.close()
            raise
        return request_id

    def _read_answer(self, request_id: int) -> Tuple[FrameHeader, bytes, Optional[int]]:
        """Reads until the answer to request_id, or an error for the connection (id 0), arrives. The
        answers to renders sent ahead are kept for take_frame, events by _read_frame; anything else
        answers nobody waiting and is dropped. A failure to read closes the client."""
        try:
            while True:
                header, body, fd = self._read_frame()
                if header.msg_type == MessageType.EVENT:
                    continue
                if header.request_id == request_id or header.request_id == 0:
                    return header, body, fd
                if header.request_id in self._ahead and self._ahead[header.request_id] is None:
                    self._ahead[header.request_id] = (header, body, fd)
                    continue
                if fd is not None:
                    os.close(fd)
        except (OSError, EnvmapdError):
            self.close()
            raise

    def _checked(self, header: FrameHeader, body: bytes, fd: Optional[int],
                 expected: int) -> Tuple[bytes, FrameHeader, Optional[int]]:
        """The reply as `expected`, or the daemon's error raised (DaemonError), or a broken peer."""
        if header.msg_type == MessageType.ERROR:
            if fd is not None:
                os.close(fd)
            code, failed_type, message = decode_error(body, self._limits)
            if header.request_id == 0 or code == ErrorCode.UNSUPPORTED_VERSION:
                self.close()  # the daemon closes after these (SPEC.md §3, §8)
            raise DaemonError(code, failed_type, message, header.request_id)
        if header.msg_type != expected:
            if fd is not None:
                os.close(fd)
            self.close()
            raise ProtocolError(f"expected message type {expected:#06x}, got {header.msg_type:#06x}")
        return body, header, fd

    def _read_frame(self, keep_partial: bool = False) -> Tuple[FrameHeader, bytes, Optional[int]]:
        # keep_partial: a timeout may interrupt only before a whole frame is buffered (wait_event).
        if keep_partial:
            while len(self._buffer) < HEADER_SIZE or \
                    len(self._buffer) < HEADER_SIZE + decode_header(bytes(self._buffer[:HEADER_SIZE]), self._limits).body_length:
                self._receive()
        header = decode_header(self._read_exact(HEADER_SIZE), self._limits)
        body = self._read_exact(header.body_length)
        self.bytes_received += HEADER_SIZE + header.body_length
        if header.msg_type == MessageType.EVENT:
            if header.request_id != 0 or header.flags:
                raise ProtocolError("an event with a request id or flags")
            self._events.append(decode_event(body))
        fd = None
        if header.flags & FLAG_FD_ATTACHED:
            if not self._fds:
                raise ProtocolError("a frame flagged FD_ATTACHED came without a file descriptor")
            fd = self._fds.popleft()
        if not self._buffer and self._fds:
            raise ProtocolError("the daemon passed a file descriptor with no frame to carry it")
        return header, body, fd

    def _read_exact(self, n: int) -> bytes:
        # The buffer grows with what arrives, not with what a header announces.
        while len(self._buffer) < n:
            self._receive()
        out = bytes(self._buffer[:n])
        del self._buffer[:n]
        return out

    def _receive(self) -> None:
        space = socket.CMSG_SPACE(16 * 4) if self._fds_allowed else 0
        flags = socket.MSG_CMSG_CLOEXEC if self._fds_allowed else 0
        if self._sock is None:
            raise ConnectionClosed("the connection is closed")
        data, ancdata, msg_flags, _ = self._sock.recvmsg(256 * 1024, space, flags)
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
