"""Where the daemon listens and how a client reaches it: the default socket paths (the user's daemon,
then the system service's) and the sockets connect_unix and connect_tcp open, again on each reconnect."""

from __future__ import annotations

import os
import socket
from typing import List, Optional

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


def open_unix(path: Optional[str], timeout: float) -> socket.socket:
    """A connected Unix stream socket: to `path`, or without one to the first of default_socket_paths()
    that answers; when none does, the OSError names each one tried."""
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
        return sock
    raise ConnectionError("no envmapd found (tried the default sockets in order): " + "; ".join(failures))


def open_tcp(host: str, port: int, timeout: float) -> socket.socket:
    """A connected TCP socket with Nagle's algorithm off (requests are small and wait for their answer)."""
    sock = socket.create_connection((host, port), timeout=timeout)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return sock
