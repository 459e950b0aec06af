"""The real Turtlebot3 as a control-loop backend: OpenCR over DYNAMIXEL 2.0, sensor board,
and optionally the LDS-02 laser and a WindSonic on its own port.

One loop step (osl_lite/loop.py calls read, then send):

    read():  wait for the board's next Sample (at most stale_sensor_s, else SensorStale)
             READ 10..181 from the OpenCR -> wheel ticks, IMU -> odometry pose
             pose past the arena walls + margin -> OutsideArena
             laser port (if any): read what it has, never wait; no whole revolution
             for stale_laser_s -> LaserStale
             WindSonic port (if any): read what it has, never wait; no good line
             for stale_windsonic_s -> WindSonicStale
             healthy: WATCHDOG=1 to systemd; SensorFrame(t, pose, MQ-3, wind, laser, vision)
    send():  at the source or out of time -> outcome set, STOP sent instead
             WRITE the 24-byte velocity at 150, then the heartbeat at 19; never waits,
             so the loop's STOP on its way out is written at once

The board's 10 Hz stream paces the loop (run it with realtime=False): a step starts
when a sample arrives, so the time from sample to command is the step's own work, not
a wait for the next timer tick. `t_s` is host time since `start()` at the sample's
arrival. The pose is wheel odometry from `start_pose`, with the IMU's yaw when
`pose_source` is "wheels+imu" (the default). With a laser port (`--laser`), the LDS-02
stream is decoded by osl_lite/hw/lds02/decoder.py; a frame carries the newest whole revolution
that arrived since the previous frame, else None (as in the simulator, the laser runs at
its own 5 Hz). Without one, `laser` is always None and obstacle flags never rise. At
start the laser must deliver a revolution within laser_start_timeout_s, before torque
is enabled. Vision comes from an optional callable returning the latest VisionSample
(None with `--camera none`).

With a WindSonic port (`--windsonic`, the anemometer wired to the Pi rather than to the
board), its lines are read by osl_lite/hw/windsonic/link.py and the newest good reading
since the previous frame is the frame's wind (else None); the board's wind is then not
used, its MQ-3 still is. At start it must deliver a good line within
windsonic_start_timeout_s, before torque is enabled.

The search ends "found" when the pose estimate is within the success radius of the
known source (as the simulator scores a run) or, with no known source (a site whose
search ends by the sensors' rule), when the controller declares it (run_loop calls
`declare()`), and "timeout" at the time limit.
`stop()` writes velocity zero and torque off, each tried even if the other fails; it
can be called any number of times and never raises.
"""

from __future__ import annotations

import contextlib
import logging
import math
import time
from collections.abc import Callable, Iterator

from osl_lite.hw.latest import LatestValueLink
from osl_lite.hw.lds02.link import LaserLink
from osl_lite.hw.opencr import control_table as opencr
from osl_lite.hw.opencr.master import DxlMaster
from osl_lite.hw.opencr.odometry import WheelOdometry
from osl_lite.hw.params import RobotIoParams
from osl_lite.hw.safety import (
    DeviceLost,
    LaserStale,
    OutsideArena,
    SafetyStop,
    SensorStale,
    WindSonicStale,
    check_pose_in_arena,
)
from osl_lite.hw.sdnotify import Notifier
from osl_lite.hw.sensor_board.link import SensorBoardLink, wind_from_sample
from osl_lite.hw.task import SearchTask
from osl_lite.hw.transport import BytePort, DeviceDisconnected
from osl_lite.hw.windsonic.link import WindSonicLink
from osl_lite.types import (
    STOP,
    Command,
    Pose,
    SensorFrame,
    VisionSample,
)

log = logging.getLogger("osl_lite.robot")

STATUS_PERIOD_S = 1.0  # how often STATUS= goes to systemd [s]


class OpenCrMismatch(RuntimeError):
    """The device at the OpenCR port is not a Turtlebot3 OpenCR."""


class RobotBackend:
    """Backend over two ports, up to four with the laser and the WindSonic. Call `start()`
    first; `outcome` None while searching."""

    def __init__(
        self,
        opencr_port: BytePort,
        sensor_port: BytePort,
        start_pose: Pose,
        task: SearchTask,
        params: RobotIoParams | None = None,
        notifier: Notifier | None = None,
        vision: Callable[[], VisionSample | None] | None = None,
        clock: Callable[[], float] = time.monotonic,
        laser_port: BytePort | None = None,
        windsonic_port: BytePort | None = None,
    ) -> None:
        self.params = params = params or RobotIoParams()
        p = params.opencr
        self.dxl_id = p.dxl_id
        # the reply timeout is the wire's, wall time, even when `clock` is simulated
        self.master = DxlMaster(opencr_port, p.reply_timeout_s, p.retries)
        self.board = SensorBoardLink(sensor_port, clock)
        self.laser = None if laser_port is None else LaserLink(laser_port, clock)
        self.windsonic = None if windsonic_port is None else WindSonicLink(windsonic_port, clock)
        self.odometry = WheelOdometry(
            start_pose,
            p.wheel_radius_m,
            p.wheel_separation_m,
            p.tick_to_rad,
            use_imu=p.pose_source == "wheels+imu",
        )
        self.task = task
        self.notifier = notifier or Notifier(environ={})
        self.vision = vision
        self.clock = clock
        self.outcome: str | None = None
        self.declared = False  # the controller declared the source (run_loop calls declare())
        self.state: opencr.OpenCrState | None = None
        self._frame: SensorFrame | None = None
        self._t0_s = 0.0
        self._wind_seq: int | None = None
        self._heartbeat = 0
        self._last_heartbeat_s: float | None = None
        self._last_status_s = -math.inf
        self.torque_touched = False
        self.fault: SafetyStop | None = None  # the first safety stop raised, kept for the log
        # called before every read: raises a stop that was asked for (SignalGuard)
        self.pending_stop: Callable[[], None] | None = None
        self._started = False
        self._fresh = False
        self.stops = 0

    @property
    def t0_s(self) -> float:
        """The clock's time [s] at start(): search time 0 (a camera's capture times
        are turned into search time with it)."""
        return self._t0_s

    @property
    def frame(self) -> SensorFrame | None:
        """The newest frame, None before start()."""
        return self._frame

    # ---------------------------------------------------------------- start-up
    def start(self) -> None:
        """Check both devices, enable torque with zero velocity, take the first sample."""
        model, firmware = self.master.ping(self.dxl_id)
        if model != opencr.MODEL_NUMBER:
            raise OpenCrMismatch(
                f"id {self.dxl_id} answered model number 0x{model:04X}, a Turtlebot3 OpenCR "
                f"is 0x{opencr.MODEL_NUMBER:04X}"
            )
        hello = self.board.wait_hello(self.params.safety.hello_timeout_s)
        log.info(
            "OpenCR firmware %d, sensor board sketch %d, schema 0x%08X",
            firmware,
            hello.sketch_version,
            hello.schema_fingerprint,
        )
        if self.laser is not None:
            self.laser.wait_first_scan(self.params.safety.laser_start_timeout_s)
            log.info("laser: LDS-02 revolutions of %d beams", len(self.laser.latest.ranges_m))
        if self.windsonic is not None:
            self.windsonic.wait_first_line(self.params.safety.windsonic_start_timeout_s)
            log.info("windsonic: wired to the Pi; its wind replaces the board's")
        self.torque_touched = True
        self._write_velocity(STOP)
        self.master.send(opencr.torque_packet(True, self.dxl_id), self.dxl_id)
        self._t0_s = self.clock()
        self._beat(force=True)
        self._frame = self._next_frame()
        self._fresh = True
        self._started = True  # from now on healthy steps ping the watchdog (after READY)

    # ---------------------------------------------------------------- backend
    def read(self) -> SensorFrame:
        """The frame of the next sample, waited for; once the search has an outcome, the
        frame it ended on."""
        assert self._frame is not None, "call start() first"
        if self.pending_stop is not None:
            self.pending_stop()
        if not self._fresh and self.outcome is None:
            with self._lost_as_fault():
                self._frame = self._next_frame()
            self._fresh = True
        return self._frame

    def send(self, command: Command) -> None:
        frame = self._frame
        assert frame is not None, "call start() first"
        if self._at_source(frame.pose):
            self.outcome = "found"
        elif frame.t_s >= self.task.time_limit_s:
            self.outcome = "timeout"
        with self._lost_as_fault():
            self._write_velocity(STOP if self.outcome else command)
            self._fresh = False  # the next read() waits for a new sample; a stop never waits
            self._beat()

    def declare(self) -> None:
        """The controller declared the source: with no known source (the site's sensors
        rule) the search ends "found" on this step."""
        self.declared = True

    def stop(self) -> bool:
        """Velocity zero, then torque off; True when both were acknowledged. Never raises."""
        self.stops += 1
        ok = True
        for what, packet in (
            ("velocity zero", opencr.velocity_packet(STOP, self.dxl_id)),
            ("torque off", opencr.torque_packet(False, self.dxl_id)),
        ):
            try:
                self.master.send(packet, self.dxl_id)
            except DeviceDisconnected as exc:  # nothing more can reach the motors
                log.error(
                    "stop: %s: %s not sent; the firmware stops the motors %.1f s after the "
                    "last heartbeat",
                    exc,
                    what,
                    opencr.HEARTBEAT_TIMEOUT_S,
                )
                return False
            except Exception as exc:  # the link may be the thing that failed
                ok = False
                log.error("stop: %s not acknowledged: %s", what, exc)
        return ok

    @contextlib.contextmanager
    def _lost_as_fault(self) -> Iterator[None]:
        """A port that failed mid-run becomes DeviceLost, kept as the fault if first."""
        try:
            yield
        except DeviceDisconnected as exc:
            lost = DeviceLost(str(exc))
            if self.fault is None:
                self.fault = lost
            raise lost from None

    # ---------------------------------------------------------------- internals
    def _at_source(self, pose: Pose) -> bool:
        if self.task.source_xy_m is None:  # the controller declares (the sensors' rule)
            return self.declared
        sx, sy = self.task.source_xy_m
        return math.hypot(pose.x_m - sx, pose.y_m - sy) <= self.task.success_radius_m

    def _write_velocity(self, command: Command) -> None:
        self.master.send(opencr.velocity_packet(command, self.dxl_id), self.dxl_id)

    def _beat(self, force: bool = False) -> None:
        """Heartbeat at 19, from the healthy loop only (the firmware stops 0.5 s after)."""
        now_s = self.clock()
        period_s = self.params.opencr.heartbeat_period_s
        if (
            not force
            and self._last_heartbeat_s is not None
            and (now_s - self._last_heartbeat_s < 0.9 * period_s)
        ):
            return
        self._heartbeat = (self._heartbeat + 1) & 0xFF
        self.master.send(opencr.heartbeat_packet(self._heartbeat, self.dxl_id), self.dxl_id)
        self._last_heartbeat_s = now_s

    def _next_frame(self) -> SensorFrame:
        safety = self.params.safety
        board = self.board
        sample = board.wait(board.stale_at_s(self._t0_s, safety.stale_sensor_s))
        if sample is None:
            self._check_fresh(board, safety.stale_sensor_s, "stale_sensor_s", SensorStale)
        assert sample is not None and board.last_value_s is not None
        arrival_s = board.last_value_s
        block = self.master.read(self.dxl_id, opencr.STATE_ADDRESS, opencr.STATE_BYTES)
        self.state = state = opencr.parse_state(block)
        pose = self.odometry.update(
            state.position_left_ticks, state.position_right_ticks, state.imu_yaw_rad
        )
        try:
            check_pose_in_arena(pose, self.task.walls, safety.arena_margin_m)
        except OutsideArena as exc:
            self.fault = exc
            raise
        laser = None
        if self.laser is not None:
            self.laser.poll()
            self._check_fresh(self.laser, safety.stale_laser_s, "stale_laser_s", LaserStale)
            laser = self.laser.take()
        if self.windsonic is not None:
            self.windsonic.poll()
            limit_s = safety.stale_windsonic_s
            self._check_fresh(self.windsonic, limit_s, "stale_windsonic_s", WindSonicStale)
            wind = self.windsonic.take_wind()
        else:
            wind = None
            if sample.wind_seq != self._wind_seq:
                self._wind_seq = sample.wind_seq
                wind = wind_from_sample(sample)
        t_s = arrival_s - self._t0_s
        if self._started:  # healthy: a fresh sample, a live OpenCR, a sane pose
            self.notifier.watchdog()
        if self._started and t_s - self._last_status_s >= STATUS_PERIOD_S:
            self._last_status_s = t_s
            self.notifier.status(
                f"searching: t {t_s:.0f} s, pose ({pose.x_m:.2f}, {pose.y_m:.2f}) m, "
                f"bad frames {self.board.bad_frames}"
            )
        return SensorFrame(
            t_s=t_s,
            pose=pose,
            mq3_adc=sample.mq3_adc,
            wind=wind,
            laser=laser,
            vision=None if self.vision is None else self.vision(),
        )

    def _check_fresh(
        self, link: LatestValueLink, limit_s: float, limit_name: str, stale: type[SafetyStop]
    ) -> None:
        """The one stale check of every streaming device: `stale` (kept as the fault)
        when its newest value is limit_s old or older."""
        age_s = link.age_s(self._t0_s)
        if age_s < limit_s:
            return
        self.fault = stale(
            f"no {link.VALUE_NAME} for {age_s:.2f} s (limit {limit_name} = {limit_s} s; "
            f"{link.rejected()})"
        )
        raise self.fault
