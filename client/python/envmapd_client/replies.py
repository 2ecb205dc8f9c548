"""What the daemon sends, as dataclasses: a frame's header, each reply's fields by their SPEC names
(HelloReply, Frame, UvBuffer, Atlas, Resources, Event) and the names of the stats counters. The
decoders that check and build them are in decoding."""

from __future__ import annotations

import array
import dataclasses
import mmap
from typing import List, Optional, Tuple, Union

from .enums import BackendRequest
from .limits import Limits


@dataclasses.dataclass
class FrameHeader:
    msg_type: int
    flags: int
    body_length: int
    request_id: int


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
