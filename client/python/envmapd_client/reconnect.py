"""Resuming after the daemon goes away (a restart by systemd or its watchdog, an upgrade, a crash): the
policy a Client is given (reconnect=), what it tells the application after each reconnect, and which
failures mean that the daemon went away rather than that a request or a reply was wrong.

A Client with a policy that loses its connection in a call reconnects to the same address, waiting
between attempts as the policy says (capped exponential backoff with jitter, so that the clients of a
restarted daemon do not all knock at once), redoes hello (same name, same versions offered) and
subscribe, sends again the renders sent ahead and not yet taken, calls on_reconnect, and then sends
the interrupted call again: a render loop gets its next frame from the new daemon with no code of its
own for it. What the old connection held dies with it: its meshes (unless kept with keep_mesh and
restored by the daemon) and its memfd frames (their release_frame becomes a no-op)."""

from __future__ import annotations

import dataclasses
import random
from typing import Callable, Iterator, Optional

from .enums import ErrorCode
from .errors import ConnectionClosed, DaemonError
from .replies import HelloReply

# Errors with request id 0 after which the daemon closes the connection (SPEC.md §4): stopping, idle
# or hello timeout, too many connections. shutting_down also answers requests by their own id.
_CLOSING_CODES = (ErrorCode.SHUTTING_DOWN, ErrorCode.TIMED_OUT, ErrorCode.BUSY, ErrorCode.HELLO_REQUIRED)


@dataclasses.dataclass(frozen=True)
class Reconnected:
    """What on_reconnect is given once the session is whole again (hello, subscription and the renders
    sent ahead redone), before the interrupted call is sent again."""

    count: int  # reconnects of this client so far, this one included (Client.reconnects)
    attempts: int  # connection attempts this reconnect took
    downtime_s: float  # from noticing the loss to the session being whole again
    cause: str  # what ended the previous connection
    hello_reply: Optional[HelloReply]  # the new session's; None where hello had not been sent before


@dataclasses.dataclass(frozen=True)
class ReconnectPolicy:
    """How a Client resumes (Client(..., reconnect=ReconnectPolicy(...)), or reconnect=True for these
    defaults). The first attempt is made at once; the k-th wait after a failed attempt is
    initial_delay * multiplier^k, at most max_delay, shortened at random by up to `jitter` of itself."""

    initial_delay: float = 0.05  # seconds
    max_delay: float = 1.0  # the cap: a restarted daemon is found at most this long after it listens
    multiplier: float = 2.0
    jitter: float = 0.5  # each wait is drawn from [(1 - jitter) * d, d]
    # Seconds of trying before the call raises ConnectionClosed (the client stays dropped; the next
    # call tries again); None: until the daemon is back.
    give_up_after: Optional[float] = None
    # How often one call is sent again after reconnects before its connection loss is raised: a
    # request that makes the daemon crash is not sent to each new daemon for ever.
    retries: int = 3
    # Called after each reconnect; it may make calls (re-upload what the old connection held), but a
    # connection loss inside it is not resumed there: it fails this attempt, and the next one calls it
    # again. Anything else it raises is raised by the interrupted call.
    on_reconnect: Optional[Callable[[Reconnected], None]] = None

    def __post_init__(self) -> None:
        if not 0 < self.initial_delay <= self.max_delay:
            raise ValueError(f"reconnect delays: need 0 < initial_delay ({self.initial_delay}) <= max_delay "
                             f"({self.max_delay})")
        if self.multiplier < 1 or not 0 <= self.jitter <= 1:
            raise ValueError(f"reconnect: multiplier {self.multiplier} must be >= 1 and jitter {self.jitter} "
                             "within [0, 1]")
        if self.give_up_after is not None and self.give_up_after <= 0:
            raise ValueError(f"reconnect: give_up_after {self.give_up_after} must be positive (None: never)")
        if self.retries < 0:
            raise ValueError(f"reconnect: retries {self.retries} must be >= 0")

    def delays(self, rng: Optional[random.Random] = None) -> Iterator[float]:
        """The waits between attempts, without end: capped exponential, each with its jitter."""
        draw = (rng or random.Random()).random
        delay = self.initial_delay
        while True:
            yield delay * (1 - self.jitter * draw())
            delay = min(self.max_delay, delay * self.multiplier)


def is_connection_loss(error: BaseException) -> bool:
    """Whether `error`, raised by a call, means the daemon went away (or is going): the stream ended or
    was reset, or the daemon said it is stopping or closed the connection itself. Not a timeout (the
    daemon may be busy), not a ProtocolError (its bytes were wrong), not an error that answers the
    request (the connection stays usable)."""
    if isinstance(error, (ConnectionClosed, ConnectionError)):
        return True
    if isinstance(error, DaemonError):
        return error.code == ErrorCode.SHUTTING_DOWN or (error.request_id == 0 and error.code in _CLOSING_CODES)
    return False


def is_attempt_failure(error: BaseException) -> bool:
    """Whether a reconnect attempt that raised `error` is worth another: the daemon is not back yet (no
    socket, refused, no answer in time, stopping, full). A ProtocolError or an error answering hello
    (unsupported_version: the new daemon does not speak these versions) ends the reconnect."""
    return is_connection_loss(error) or isinstance(error, OSError)
