"""Requests as bytes: each encode_* returns one whole frame (header and body) for a request id, its
fixed fields laid out by the wire schema of the version the request is sent in; the dataclasses here
(Render, GetUvs, their qualities, EnvironmentImage) are what the encoders take. Wire bytes are
checked against SPEC.md §9's examples and the C++ encoder's (tests/test_codec.py)."""

from __future__ import annotations

import array
import dataclasses
import struct
import sys
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

from .enums import (QUALITY_DIRECTION_ERROR_SET, AtlasLayout, Delivery, ImageFormat, Projection, QualityPreset,
                    RenderMode, RoomKind, TextureFilter, UvKind)
from .limits import MAX_ATLAS_LEVEL
from .wire import (FRAME_VERSION, HEADER, MAGIC, MAX_PROTOCOL_VERSION, MIN_PROTOCOL_VERSION, MessageType,
                   _WIRE_FORMATS, _wire_layout)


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


@dataclasses.dataclass
class RenderPreset:
    """Version 4's render fields (SPEC.md §5.6): the preset the request starts from, its projection and
    its samples per pixel; the defaults leave all three to the daemon."""

    preset: int = QualityPreset.DEFAULT
    projection: int = Projection.DEFAULT
    samples_per_axis: int = 0  # GL modes: N x N samples per pixel (0: the preset's)


@dataclasses.dataclass
class UvPreset:
    """Version 4's get_uvs fields (SPEC.md §5.8)."""

    preset: int = QualityPreset.DEFAULT
    projection: int = Projection.DEFAULT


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


def _pack_fields(message: str, values: Mapping[str, Any], version: int = MIN_PROTOCOL_VERSION) -> bytes:
    """The fixed fields of `message`, each from values[name] (a sequence for a vector); reserved words 0."""
    out = []
    for name, kind in _wire_layout(message, version):
        fmt = "<" + _WIRE_FORMATS[kind]
        if kind != "reserved" and name not in values:
            raise ValueError(f"{message}: no value for its field {name} (a field this package does not fill)")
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
    preset: Optional[RenderPreset] = None    # set with quality: the version 4 layout


def encode_render(request_id: int, r: Render) -> bytes:
    """The version 1 and 2 layout without r.quality; with it, the version 3 layout, and with r.preset
    too, the version 4 layout (SPEC.md §5.6)."""
    fields: Dict[str, Any] = dict(eye=r.eye, target=r.target, up=r.up, vertical_fov_deg=r.vertical_fov_deg,
                                  width=r.width, height=r.height, mode=r.mode, box_projection=r.box_projection,
                                  format=r.image_format, delivery=r.delivery)
    if r.quality is not None:
        q = r.quality
        fields.update(quality_flags=q.flags, max_direction_error=q.max_direction_error,
                      texture_filter=q.texture_filter, reference_samples=q.reference_samples)
    if r.quality is not None and r.preset is not None:
        fields.update(quality_preset=r.preset.preset, projection=r.preset.projection,
                      samples_per_axis=r.preset.samples_per_axis)
    version = 1 if r.quality is None else 3 if r.preset is None else 4
    body = _pack_fields("render", fields, version)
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
    preset: Optional[UvPreset] = None    # set with quality: the version 4 layout


def encode_get_uvs(request_id: int, g: GetUvs) -> bytes:
    """The version 1 and 2 layout without g.quality; with it, the version 3 layout, and with g.preset
    too, the version 4 layout (SPEC.md §5.8)."""
    fields: Dict[str, Any] = dict(eye=g.eye, cull_backfaces=g.cull_backfaces,
                                  object_transform=_mat4_values(g.object_transform), uv_kind=g.uv_kind,
                                  atlas_layout=g.atlas_layout, face_size=g.face_size, gutter=g.gutter)
    if g.quality is not None:
        fields.update(quality_flags=g.quality.flags, max_direction_error=g.quality.max_direction_error)
    if g.quality is not None and g.preset is not None:
        fields.update(quality_preset=g.preset.preset, projection=g.preset.projection)
    version = 1 if g.quality is None else 3 if g.preset is None else 4
    body = _pack_fields("get_uvs", fields, version)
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


def encode_get_atlas(request_id: int, image_format: int = 1, delivery: int = 0, level: int = 0) -> bytes:
    """v2: the daemon's atlas, or its mip `level` (faces and gutter halved `level` times, SPEC.md §5.17)."""
    if not 0 <= level <= MAX_ATLAS_LEVEL:
        raise ValueError(f"atlas level {level} is outside [0, {MAX_ATLAS_LEVEL}]")
    return encode_frame(MessageType.GET_ATLAS, request_id,
                        _pack_fields("get_atlas", {"format": image_format, "delivery": delivery, "level": level}))


def encode_subscribe(request_id: int, events: int) -> bytes:
    return encode_frame(MessageType.SUBSCRIBE, request_id, _pack_fields("subscribe", {"events": events}))


def encode_keep_mesh(request_id: int, index: int, generation: int) -> bytes:
    """v2: let a mesh this connection uploaded outlive it (SPEC.md §5.15)."""
    return encode_frame(MessageType.KEEP_MESH, request_id,
                        _pack_fields("keep_mesh", {"index": index, "generation": generation}))
