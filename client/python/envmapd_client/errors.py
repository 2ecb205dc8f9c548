"""What the client raises. EnvmapdError is the base of all of them; a socket timeout (TimeoutError)
and other OSErrors of the socket come through as they are."""

from __future__ import annotations

from .enums import ErrorCode


class EnvmapdError(Exception):
    """Base of every error this package raises on its own."""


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
