"""Why a robot run stops itself, and the signal guard that turns SIGTERM/SIGINT into a stop.

Every stop path ends the same way (osl_lite/hw/robot_run.py): velocity zero, torque off,
the reason logged, the step log flushed. This module only decides *that* the run must
stop and says why, in one line:

| reason              | raised where                                  | exit status |
|---------------------|-----------------------------------------------|-------------|
| signal              | SignalGuard: SIGTERM or SIGINT                | 128 + signal|
| stale sensor        | RobotBackend.read: no sample for stale_sensor_s | 1         |
| stale laser         | RobotBackend.read: no revolution for stale_laser_s (--laser) | 1  |
| stale windsonic     | RobotBackend.read: no good line for stale_windsonic_s (--windsonic) | 1 |
| outside the arena   | RobotBackend.read: pose estimate past a wall + margin | 1   |
| device lost         | RobotBackend: a port failed mid-run ("OpenCR on PORT disconnected") | 1 |
| exception           | anything else raised in the loop              | 1           |

Back-stops outside this process: the unit's ExecStopPost runs `osl-lite stop-motors`
after any exit, and the firmware zeroes the velocity 0.5 s after the last heartbeat
(sent only from the healthy loop).
"""

from __future__ import annotations

import logging
import signal
from types import FrameType

from osl_lite.geometry import Polygon
from osl_lite.types import Pose

log = logging.getLogger("osl_lite.robot")

EXIT_FAULT = 1


class SafetyStop(Exception):
    """The run must stop now; `reason` is one line for the log, `exit_code` for the shell."""

    def __init__(self, reason: str, exit_code: int = EXIT_FAULT) -> None:
        super().__init__(reason)
        self.reason = reason
        self.exit_code = exit_code


class SensorStale(SafetyStop):
    """No fresh sensor-board sample for longer than allowed."""


class LaserStale(SafetyStop):
    """No whole laser revolution for longer than allowed (obstacles would go unseen)."""


class WindSonicStale(SafetyStop):
    """No good line from a directly wired WindSonic for longer than allowed."""


class OutsideArena(SafetyStop):
    """The pose estimate left the arena: the odometry or the start pose is wrong."""


class DeviceLost(SafetyStop):
    """A device's port failed mid-run (unplugged, powered off, the emulator killed)."""


class StopRequested(SafetyStop):
    """SIGTERM or SIGINT: a clean stop that was asked for."""


def check_pose_in_arena(pose: Pose, walls: Polygon, margin_m: float) -> None:
    """OutsideArena when the pose is outside the walls' polygon and more than margin_m
    from it (the distance to the nearest wall, any orientation)."""
    if walls.contains_point(pose.x_m, pose.y_m):
        return
    distance_m = float(walls.boundary_distance_m(pose.x_m, pose.y_m))
    if distance_m <= margin_m:
        return
    x_min, x_max, y_min, y_max = walls.bounds_m
    raise OutsideArena(
        f"pose estimate ({pose.x_m:.2f}, {pose.y_m:.2f}) m is outside the arena by "
        f"{distance_m:.2f} m, more than arena_margin_m = {margin_m} m (walls of "
        f"{len(walls.vertices_m)} vertices within x {x_min:g}..{x_max:g}, y {y_min:g}..{y_max:g} m)"
    )


class SignalGuard:
    """Context manager: the first SIGTERM or SIGINT raises StopRequested in the main
    thread; after that, or once `hold()` is called (the stop path has begun), signals
    are only logged, so nothing interrupts the motors being stopped. The previous
    handlers come back on exit unless a signal came (below).

    A handler's exception lands wherever the main thread happens to be, and Python drops
    one raised inside a finaliser or a callback it calls itself ("Exception ignored in
    ..."). So the request is also kept: `raise_pending()`, which the backend calls on
    every read, raises it again until `hold()`; a dropped stop costs one step, never the
    stop.

    Once a signal has stopped the run, leaving the guard does not bring the old handlers
    back: the process is on its way out, and a second SIGTERM or Ctrl-C (an impatient
    user, systemd's stop) must not kill it with the default action before run.json and
    the summary are written, nor change its exit status (143 / 130). So both signals are
    ignored (SIG_IGN) from then on, for the whole process: a Python handler would not do,
    since Python puts the default actions back while it shuts down (it leaves SIG_IGN
    alone), and blocking them in one thread would not either (numpy's worker threads
    would take them). Without a signal, the old handlers come back."""

    SIGNALS = (signal.SIGTERM, signal.SIGINT)

    def __init__(self) -> None:
        self.received: list[str] = []
        self.stop_requested: StopRequested | None = None
        self._holding = False  # signals are only logged from now on
        self._stopping = False  # the stop path has begun (hold())
        self._previous: dict[int, object] = {}

    def hold(self) -> None:
        self._holding = True
        self._stopping = True

    def raise_pending(self) -> None:
        """Raise the signal's StopRequested again if it was asked for and the stop path
        has not begun (the first raise was dropped); otherwise nothing."""
        if self.stop_requested is not None and not self._stopping:
            raise self.stop_requested

    def _handle(self, signum: int, _frame: FrameType | None) -> None:
        name = signal.Signals(signum).name
        self.received.append(name)
        if self._holding:
            log.warning("%s received while stopping: the stop goes on", name)
            return
        self._holding = True
        self.stop_requested = StopRequested(f"{name} received", exit_code=128 + signum)
        raise self.stop_requested

    def __enter__(self) -> SignalGuard:
        for signum in self.SIGNALS:
            self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.stop_requested is not None:
            for signum in self.SIGNALS:  # see the class docstring
                signal.signal(signum, signal.SIG_IGN)
            return
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)  # type: ignore[arg-type]
