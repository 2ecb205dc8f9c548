"""The wire's framing and schema (SPEC.md §2, §3, §8): protocol versions, the frame header, the message
types and the version that added each, and every message's fixed fields as the C++ codec lays them out
(_wire_schema.json). Encoders and decoders read their layouts from here and nowhere else."""

from __future__ import annotations

import enum
import importlib.resources
import json
import struct
from typing import Dict, List, Tuple

MIN_PROTOCOL_VERSION = 1
# version 2: v1 plus release_frame, get_resources, keep_mesh, get_atlas, events; version 3: render and
# get_uvs carry the request's quality; version 4: its quality preset and projection (SPEC.md §8)
MAX_PROTOCOL_VERSION = 4
PROTOCOL_VERSION = MAX_PROTOCOL_VERSION  # the newest this package speaks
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

# The struct codes of the wire types (SPEC.md §2); a vector is a tuple of floats.
_WIRE_FORMATS = {"u32": "I", "reserved": "I", "u64": "Q", "f32": "f", "bool": "I", "enum": "I", "vec2": "2f",
                 "vec3": "3f", "mat4": "16f"}


# The package this module is in: _wire_schema.json sits beside it (files() takes a package, not a module).
_PACKAGE = __name__.rpartition(".")[0]


def _load_wire_schema() -> Dict[str, Tuple[Tuple[str, str, int, int], ...]]:
    """Each message's fixed fields in wire order, (name, type, offset, since), from _wire_schema.json:
    envmap_protocol_dump --wire-schema writes it from the C++ codec's schema. A table two languages share
    is data, so it is JSON rather than generated Python; importlib.resources finds it wherever the package
    is installed (it ships as package data)."""
    text = importlib.resources.files(_PACKAGE).joinpath("_wire_schema.json").read_text(encoding="utf-8")
    return {message: tuple((f["name"], f["type"], f["offset"], f["since"]) for f in fields)
            for message, fields in json.loads(text)["messages"].items()}


_WIRE_FIELDS = _load_wire_schema()


def _wire_layout(message: str, version: int) -> List[Tuple[str, str]]:
    """The fixed fields (name, type) of `message` in the layout of protocol `version`, from the C++ codec's
    schema (_wire_schema.json): the one description of them both encoders and decoders read."""
    return [(name, kind) for name, kind, _, since in _WIRE_FIELDS[message] if since <= version]
