"""The protocol's enumerations and bit masks (SPEC.md §2's enum table, §5.6, §5.19), by their SPEC
names. IntEnums, so a value compares equal to the u32 on the wire; the message types are in wire."""

from __future__ import annotations

import enum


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


class QualityPreset(enum.IntEnum):
    """Version 4 (SPEC.md §5.6): the set of quality values a render or get_uvs starts from."""

    DEFAULT = 0    # the daemon's --quality
    FAST = 1       # one sample per pixel, no refinement, no box projection
    BALANCED = 2   # 2x2 samples, refinement to 0.25 texel, box projection in a captured room
    REFERENCE = 3  # 4x4 samples, refinement to 0.1 texel


class Projection(enum.IntEnum):
    """Version 4 (SPEC.md §5.6): where the reflected environment is looked up from."""

    DEFAULT = 0   # the preset's rule: box projection where the environment was captured in the room
    INFINITE = 1  # the environment at infinity
    BOX = 2       # parallax-corrected against the room's box


QUALITY_EXACT_POSE = 1 << 0           # render: draw this pose even where it is the kiosk's default pose
QUALITY_DIRECTION_ERROR_SET = 1 << 1  # max_direction_error replaces the daemon's --max-direction-error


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


class EventKind(enum.IntEnum):
    ENVIRONMENT_CHANGED = 0
    SCENE_CHANGED = 1
    SHUTTING_DOWN = 2


ALL_EVENTS = 0b111  # subscribe mask: bit k = EventKind k
