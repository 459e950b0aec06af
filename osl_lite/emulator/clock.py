"""Simulated time for the emulated robot: the emulator and the host code read one clock.

With a `SimulatedClock`, `RobotEmulator.serve` runs in lockstep instead of at 10 Hz of
wall time: it steps the physics (and advances the clock by one control period) as soon
as the host has answered the last sample with a velocity write, or when the host is
waiting on a paused or silent device. The host code given the same clock
(`run_robot(clock=...)`, every link's `clock`) then measures every timeout, stale limit,
heartbeat and watchdog period in simulated seconds, so tests assert behaviour ("stopped
0.5 s after the last sample") and not wall-clock windows, and a 25 s search takes about
a second.

When the host is waiting is said by the host, never guessed from the wall clock. Each
of its reads looks at the clock first and, when it waited its whole read timeout and got
no byte, says so (`host_waited()`, from hw/transport.py `read_came_empty`). Each time the
emulator writes to or reads from the host it calls `clear_waits()`, which starts a new
epoch. A report counts only if its thread last looked at the clock in the current epoch,
and only once SETTLE_WALL_S of wall time has passed since the epoch began: then the read
began after everything the emulator had sent had had time to cross the pty (a pty hands
written bytes to the reader through a kernel work queue, late on a busy machine), and
still found nothing, so the host is truly waiting. A report that a busy machine delayed past the emulator's next
write is stale and ignored, and a host that is merely slow (a loaded machine, a long
controller step) is never overtaken, however long it takes. A test thread that waits for
simulated time with no host running reports the same way (tests/emulator_harness.py).
"""

from __future__ import annotations

import threading
import time

# wall time after the emulator's last write before an empty read says the host waits:
# room for the bytes to cross the pty on a loaded machine [s]
SETTLE_WALL_S = 0.02


class SimulatedClock:
    """A monotonic clock [s] that moves only when the emulator advances it."""

    def __init__(self, start_s: float = 1000.0) -> None:
        self._now_s = start_s
        self._lock = threading.Lock()
        self._epoch = 0  # clear_waits() calls so far
        self._waiting = False  # a report of the current epoch came
        self._epoch_began_s = time.monotonic()  # wall time of the last clear_waits()
        self._seen = threading.local()  # .epoch: the epoch this thread last looked in

    def __call__(self) -> float:
        self._seen.epoch = self._epoch
        return self._now_s

    def advance(self, dt_s: float) -> None:
        self._now_s += dt_s

    def host_waited(self) -> None:
        """This thread looked at the clock, then read for a whole read timeout and got
        nothing; counted only if the emulator sent nothing since it looked, and its last
        write is SETTLE_WALL_S old."""
        with self._lock:
            settled = time.monotonic() - self._epoch_began_s >= SETTLE_WALL_S
            if settled and getattr(self._seen, "epoch", None) == self._epoch:
                self._waiting = True

    def clear_waits(self) -> None:
        """Bytes went to or came from the host: a new epoch, earlier reports say nothing."""
        with self._lock:
            self._epoch += 1
            self._waiting = False
            self._epoch_began_s = time.monotonic()

    def host_is_waiting(self) -> bool:
        """A report of the current epoch came: the host waits for something not sent."""
        with self._lock:
            return self._waiting
