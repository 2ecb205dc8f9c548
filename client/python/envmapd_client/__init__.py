"""A client of envmapd, the environment-mapping render daemon: standard library only, typed throughout
and shipped with py.typed, so mypy --strict checks the programs that use it.

It implements protocol/SPEC.md (versions 1 to 3) by itself: framing, every request the daemon takes and
every reply it sends, with the lengths and counts of each reply checked against limits before use.

    with envmapd_client.Client.connect_unix("/run/envmapd/envmapd.sock") as c:
        c.hello("my-script")
        frame = c.render(Render(width=320, height=240, image_format=ImageFormat.PNG))
        open("out.png", "wb").write(frame.data)

Errors: a DaemonError carries the daemon's code and message exactly as it sent them (the connection stays
usable); ProtocolError means the daemon's bytes broke the spec, ConnectionClosed that the stream ended,
and socket.timeout / TimeoutError that no answer came in time. After anything but a DaemonError the
connection is closed, since the stream can no longer be trusted to be at a frame boundary; a client
made with reconnect= (a ReconnectPolicy) connects again instead when the daemon went away, and on the
next call after any other such failure (envmapd_client.reconnect says what it redoes).

Versions: hello offers 1..4 unless the Client was made with other min_version / max_version (1, 1 makes
a version 1 client). The version 2 calls (release_frame, resources, keep_mesh) on a session that settled
on version 1 raise VersionError and send nothing, as does a quality (Render.quality, GetUvs.quality) on a
session older than version 3 and a preset (Render.preset, GetUvs.preset) on one older than version 4. On a version 2 session, memfd frames count against the
daemon's per-connection bound until released (SPEC.md §6.1): close frame.data, then
release_frame(frame.sequence).

Every name is imported from the package itself; its modules, each one concern, are: wire (framing,
message types, the wire schema read from _wire_schema.json, which envmap_protocol_dump --wire-schema
generates from the C++ codec), enums, errors, limits, encoding (requests), replies and decoding,
sockets, stream (frames and fds off a socket), memfd, reconnect and client (the Client).
"""

from __future__ import annotations

from .client import MAX_RENDERS_AHEAD, Client
from .decoding import (MAX_STATS_COUNTERS, STATS_NAME_BYTES, decode_atlas, decode_error, decode_event, decode_frame,
                       decode_header, decode_hello_reply, decode_resources, decode_stats, decode_uv_buffer)
from .encoding import _pack_fields as _pack_fields  # for the tests' layout checks
from .encoding import (EnvironmentImage, GetUvs, Render, RenderPreset, RenderQuality, UvPreset, UvQuality,
                       encode_frame, encode_get_atlas,
                       encode_get_resources, encode_get_stats, encode_get_uvs, encode_hello, encode_keep_mesh,
                       encode_ping, encode_release_frame, encode_release_mesh, encode_render, encode_select_scene,
                       encode_subscribe, encode_upload_environment, encode_upload_mesh, png_size, translation)
from .enums import (ALL_EVENTS, QUALITY_DIRECTION_ERROR_SET, QUALITY_EXACT_POSE, AtlasLayout, Backend, BackendRequest,
                    Delivery, EnvironmentLayout, ErrorCode, EventKind, ImageFormat, ObjectKind, Projection,
                    QualityPreset, RenderMode, RoomKind, TextureFilter, UvKind)
from .errors import ConnectionClosed, DaemonError, EnvmapdError, ProtocolError, UsageError, VersionError
from .limits import MAX_ATLAS_LEVEL, Limits, atlas_level_count
from .reconnect import Reconnected, ReconnectPolicy, is_connection_loss
from .replies import (RESOURCES_FIELDS, STATS_FIELDS, Atlas, Event, Frame, FrameHeader, HelloReply, Resources,
                      UvBuffer, UvVertex)
from .sockets import SYSTEM_SOCKET_PATH, default_socket_path, default_socket_paths
from .wire import _WIRE_FIELDS as _WIRE_FIELDS  # for the tests' layout checks
from .wire import (FIRST_VERSION, FLAG_FD_ATTACHED, FRAME_VERSION, HEADER, HEADER_SIZE, MAGIC, MAX_PROTOCOL_VERSION,
                   MIN_PROTOCOL_VERSION, PROTOCOL_VERSION, REPLY_BIT, MessageType)

__all__ = [
    # the connection
    "Client", "MAX_RENDERS_AHEAD", "ReconnectPolicy", "Reconnected", "is_connection_loss",
    "SYSTEM_SOCKET_PATH", "default_socket_path", "default_socket_paths",
    # errors
    "EnvmapdError", "DaemonError", "ProtocolError", "ConnectionClosed", "UsageError", "VersionError",
    # the wire
    "MIN_PROTOCOL_VERSION", "MAX_PROTOCOL_VERSION", "PROTOCOL_VERSION", "MAGIC", "FRAME_VERSION", "HEADER",
    "HEADER_SIZE", "FLAG_FD_ATTACHED", "REPLY_BIT", "MessageType", "FIRST_VERSION",
    # enumerations and masks
    "ErrorCode", "RenderMode", "ImageFormat", "Delivery", "TextureFilter", "QualityPreset", "Projection", "Backend", "BackendRequest",
    "ObjectKind", "RoomKind", "UvKind", "AtlasLayout", "EnvironmentLayout", "EventKind", "ALL_EVENTS",
    "QUALITY_EXACT_POSE", "QUALITY_DIRECTION_ERROR_SET",
    # limits
    "Limits", "MAX_ATLAS_LEVEL", "atlas_level_count",
    # requests
    "Render", "RenderQuality", "RenderPreset", "GetUvs", "UvQuality", "UvPreset", "EnvironmentImage", "png_size", "translation",
    "encode_frame", "encode_hello", "encode_select_scene", "encode_upload_mesh", "encode_upload_environment",
    "encode_render", "encode_get_uvs", "encode_get_stats", "encode_ping", "encode_release_mesh",
    "encode_release_frame", "encode_get_resources", "encode_keep_mesh", "encode_get_atlas", "encode_subscribe",
    # replies
    "FrameHeader", "HelloReply", "Frame", "UvVertex", "UvBuffer", "Event", "Atlas", "Resources",
    "RESOURCES_FIELDS", "STATS_FIELDS", "STATS_NAME_BYTES", "MAX_STATS_COUNTERS",
    "decode_header", "decode_hello_reply", "decode_frame", "decode_uv_buffer", "decode_atlas", "decode_event",
    "decode_error", "decode_stats", "decode_resources",
]
