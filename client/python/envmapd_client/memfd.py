"""Mapping a memfd the daemon passed with a frame or an atlas (SPEC.md §6): its seals and size are
checked before it is mapped read-only, and the fd is closed whatever happens."""

from __future__ import annotations

import fcntl
import mmap
import os

from .errors import ProtocolError


def map_sealed_memfd(fd: int, size: int) -> mmap.mmap:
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
