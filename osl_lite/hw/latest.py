"""The latest-value link: the host's end of a device that streams values on its own.

The sensor board, the LDS-02 and a directly wired WindSonic all push a stream; the loop
wants only the newest value, once. One class does that for all three, over a pure
decoder (`decode(bytes) -> list of values`, each device's own):

    poll()            read what the port has (bounded, never waits); keep the newest
                      value, count the superseded ones in `skipped`
    wait(deadline_s)  the newest value not handed out yet, waiting for it until
                      deadline_s (the port's short read timeout paces the wait); None
                      when none came by then
    take()            the newest value not handed out yet, or None; never waits
    wait_first(timeout_s)  drop what the port buffered, then wait for a first value;
                      False when none came (the device's own Silent error names it)
    age_s(since_s)    how long since the newest value arrived, or since `since_s` when
                      that is later (the search's start): what a stale check compares
                      with its limit; stale_at_s(since_s, limit_s) when it will exceed it

`last_value_s` is the clock's time at the newest value's arrival, None before one. The
clock is injected (time.monotonic by default) and the link never sleeps, so tests may
run it on simulated time: a fake port's read advances a fake clock.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Generic, TypeVar

from osl_lite.hw.transport import BytePort, read_came_empty

Value = TypeVar("Value")


class LatestValueLink(Generic[Value]):
    """Keeps the newest value a device streamed. Counters: values, skipped."""

    MAX_READS = 16  # per poll: drains a pty's 4 KiB chunks, bounded
    VALUE_NAME = "value"  # what one value is, for messages ("laser revolution")

    def __init__(self, port: BytePort, clock: Callable[[], float] = time.monotonic) -> None:
        self.port = port
        self.clock = clock
        self.latest: Value | None = None
        self.last_value_s: float | None = None
        self.values = 0  # every value decoded
        self.skipped = 0  # values superseded by a newer one before they were taken

    def decode(self, data: bytes) -> list[Value]:
        """The values `data` completes, in order (each device's link says how)."""
        raise NotImplementedError

    def rejected(self) -> str:
        """What the decoder refused so far, in a few words (for a stale message)."""
        return "no decoder counts"

    def _feed(self, data: bytes) -> None:
        if not data:
            return
        values = self.decode(data)
        if values:
            self.values += len(values)
            self.skipped += len(values) - 1 + (self.latest is not None)
            self.latest = values[-1]
            self.last_value_s = self.clock()

    def poll(self) -> None:
        """Read whatever the port has now, at most MAX_READS times; never waits."""
        for _ in range(self.MAX_READS):
            waiting = self.port.in_waiting
            if not waiting:
                return
            self._feed(self.port.read(waiting))

    def wait_until(self, done: Callable[[], bool], deadline_s: float) -> bool:
        """Read until `done()` (True) or the clock reaches `deadline_s` (False). Each
        read waits at most the port's read timeout for its first byte."""
        while not done():
            if self.clock() >= deadline_s:
                return False
            data = self.port.read(max(1, self.port.in_waiting))
            if not data:
                read_came_empty(self.clock)
            self._feed(data)
        return True

    def take(self) -> Value | None:
        """The newest value not handed out yet, or None."""
        value, self.latest = self.latest, None
        return value

    def wait(self, deadline_s: float) -> Value | None:
        """The newest value not handed out yet, waiting for one until `deadline_s`."""
        if not self.wait_until(lambda: self.latest is not None, deadline_s):
            return None
        self.poll()  # a newer value may already be there
        return self.take()

    def wait_first(self, timeout_s: float) -> bool:
        """Drop what was buffered, then wait up to `timeout_s` for a value (kept in
        `latest` for the first frame); False when none came."""
        self.port.reset_input_buffer()
        self.latest = None
        return self.wait_until(lambda: self.latest is not None, self.clock() + timeout_s)

    def _fresh_since_s(self, since_s: float) -> float:
        # values from before the search started (start-up checks) do not count
        return since_s if self.last_value_s is None else max(self.last_value_s, since_s)

    def age_s(self, since_s: float) -> float:
        """Seconds since the newest value arrived, or since `since_s` if that is later."""
        return self.clock() - self._fresh_since_s(since_s)

    def stale_at_s(self, since_s: float, limit_s: float) -> float:
        """The clock time at which `age_s(since_s)` reaches `limit_s` if nothing comes."""
        return self._fresh_since_s(since_s) + limit_s
