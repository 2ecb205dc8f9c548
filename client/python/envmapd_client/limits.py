"""The bounds a reply is checked against before anything is allocated for it: the daemon's limits
(SPEC.md §4, announced in hello_reply) and the mip levels an atlas has (SPEC.md §5.17)."""

from __future__ import annotations

import dataclasses
from typing import Tuple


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


MAX_ATLAS_LEVEL = 6  # the largest gutter, 64, halves 6 times (SPEC.md §5.17)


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
