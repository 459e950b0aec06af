"""A Turtlebot3 on pseudo-terminals: the emulated OpenCR, sensor board, LDS-02 and
(optionally) a WindSonic wired to the Pi, simulator physics.

`osl-lite emulate` runs one of these; tests and the serial benchmark run it in a thread.
Three pty pairs (os.openpty), four with windsonic=True: the host code opens the slave
ends (printed device paths) exactly as it opens /dev/ttyACM0, the board's port, the
laser's port and the WindSonic's on the robot. `paths` is (opencr, sensors), `laser_path`
the third (None with laser=False), `windsonic_path` the last (None without windsonic).

- OpenCR end: every byte that arrives goes to `OpenCrSlave` (opencr_slave.py), which
  answers PING, READ and WRITE at ID 200 from its control table at once. The motors
  follow the velocity at 150..173 only while torque is on and the heartbeat at 19
  changed within 500 ms (the firmware's dead-man rule).
- Physics, every control period (0.1 s wall clock; with a SimulatedClock, in lockstep
  with the host instead, see clock.py): the simulator steps with the command the motors
  follow; the true wheel travel goes into the table as encoder
  ticks (int32, wrapping) and wheel speeds, the true yaw as the IMU quaternion.
- Sensor-board end: after each physics step one Sample (the simulator's MQ-3 reading
  and, when the WindSonic had a new output, its speed and FROM direction) goes out
  through the generated codec; a Hello at start-up and every second.
- Laser end: after each physics step, before the Sample, the LD08 packets of one control
  period of rotation (2300 points/s, 360 x the simulator's laser rate in deg/s) read from
  the simulator's latest scan (lds02.Lds02Streamer), so a host that has the Sample also
  has the packets of that period.
- WindSonic end (windsonic=True, a fourth pty at `windsonic_path`): after each physics
  step, before the Sample, a Gill polar continuous line (windsonic.format_windsonic) when
  the simulator's anemometer had a new output, so at its output rate (4 Hz by default).
  With board_wind=False the board's samples carry no wind (marked stale), as a board
  with no WindSonic on it would send.

The simulator is set up to never end an episode: the success radius is 0, collisions
only block the move, the time limit is far away. Whether the robot reached the source
(within the scenario's own success radius) is recorded in `reached_source_s`.

For commissioning (`osl-lite commission`): `clean_air=True` closes the source (no puff
is released, as a lab shuts its source to commission the MQ-3), and `mq3_warming_adc`
adds a warming MOX sensor's creep to every reading: that offset [ADC counts] at power-up
(the emulator's start), decaying with `mq3_warming_tau_s` (a warming sensor's reading
settles over minutes; the drift is offset / tau at first).

For tests: `pause_sensors` stops the sample stream, `corrupt_every = N` sends every Nth
sample frame with one bit flipped and a few garbage bytes before it, and
`latencies_s` holds, for each sample, the time until the next velocity write arrived;
`pause_laser` stops the laser stream (the rotation goes on unseen), `corrupt_laser_every
= N` flips one bit in every Nth laser packet; `pause_windsonic` stops the WindSonic's
lines, `corrupt_windsonic_every = N` flips one bit between STX and ETX of every Nth line.
"""

from __future__ import annotations

import dataclasses
import math
import os
import select
import struct
import threading
import time
import tty
from collections.abc import Callable

from osl_lite.emulator.clock import SimulatedClock
from osl_lite.emulator.opencr_slave import OpenCrSlave
from osl_lite.hw.lds02.decoder import Lds02Streamer
from osl_lite.hw.opencr import control_table as opencr
from osl_lite.hw.opencr import dynamixel as dxl
from osl_lite.hw.sensor_board import protocol as proto
from osl_lite.hw.windsonic.line import format_windsonic
from osl_lite.robot_geometry import RPM_TO_MPS, TICK_TO_RAD, WHEEL_RADIUS_M
from osl_lite.sim.env import OslEnv
from osl_lite.sim.scenarios import Scenario
from osl_lite.types import LaserScan, Pose

HELLO_PERIOD_S = 1.0  # [s] as the sketch
SKETCH_VERSION = 0xE0  # the emulator's "sketch version" in its Hello
GARBAGE = b"\x13\x37\x00\xff"  # what a corrupted stretch of line looks like here
BATTERY_V = 12.0  # [V]
LOCKSTEP_POLL_WALL_S = 0.005  # [s] on simulated time, how long one wait for the host lasts
MQ3_WARMING_TAU_S = 300.0  # [G] a MOX heater settles over minutes
_INT32 = 1 << 32


def _int32(value: float) -> int:
    """Round to an int32 counter, wrapping like the motor's register."""
    wrapped = int(round(value)) % _INT32
    return wrapped - _INT32 if wrapped >= 1 << 31 else wrapped


def emulated_scenario(scenario: Scenario, start_pose: Pose | None = None) -> Scenario:
    """The scenario as physics only: the episode never ends on its own."""
    starts = scenario.starts if start_pose is None else (start_pose,)
    return dataclasses.replace(
        scenario, starts=starts, success_radius_m=0.0, collision_ends_trial=False, time_limit_s=1e5
    )


class RobotEmulator:
    """Emulated OpenCR + sensor board (+ laser, + WindSonic). `open()` -> (opencr_path,
    sensors_path); `serve()`."""

    def __init__(
        self,
        scenario: Scenario,
        seed: int = 0,
        start_index: int = 0,
        start_pose: Pose | None = None,
        fingerprint: int = proto.SCHEMA_FINGERPRINT,
        corrupt_every: int = 0,
        clock: Callable[[], float] = time.monotonic,
        laser: bool = True,
        corrupt_laser_every: int = 0,
        windsonic: bool = False,
        board_wind: bool = True,
        corrupt_windsonic_every: int = 0,
        clean_air: bool = False,
        mq3_warming_adc: float = 0.0,
        mq3_warming_tau_s: float = MQ3_WARMING_TAU_S,
        idle_tick_wall_s: float = LOCKSTEP_POLL_WALL_S,
    ) -> None:
        if clean_air:
            scenario = dataclasses.replace(
                scenario, plume=dataclasses.replace(scenario.plume, release_rate_hz=0.0)
            )
        self.scenario = scenario
        self.mq3_warming_adc = mq3_warming_adc
        self.mq3_warming_tau_s = mq3_warming_tau_s
        self.idle_tick_wall_s = idle_tick_wall_s  # lockstep: one wait for the host [s]
        self.env = OslEnv(emulated_scenario(scenario, start_pose))
        self.seed = seed
        self.start_index = 0 if start_pose is not None else start_index
        self.fingerprint = fingerprint
        self.clock = clock
        self.period_s = scenario.control_period_s
        self.slave = OpenCrSlave()
        self.slave.set("battery_voltage", int(BATTERY_V * 100))
        self.slave.set("battery_percent", 100 * 100)
        self.slave.set("motor_connect", 1)
        self.slave.set("orientation_w", 1.0)
        self.ticks_per_m = 1.0 / (WHEEL_RADIUS_M * TICK_TO_RAD)
        self._ticks = [0.0, 0.0]
        self.pause_sensors = False
        self.corrupt_every = corrupt_every
        self.samples_sent = 0
        self.velocity_writes = 0
        self.latencies_s: list[float] = []
        self._sample_sent_s: float | None = None
        self._answered = False  # a velocity write came since the last physics step
        # for tests: called after each physics step with its time [s] (simulated time only)
        self.after_tick: Callable[[float], None] | None = None
        self.reached_source_s: float | None = None
        self.steps = 0
        self._wind_seq = 0
        self._wind: tuple[int, int] | None = None  # (cm/s, deg or blank) of the last output
        self._fds: list[int] = []
        self._opencr_fd = self._sensor_fd = -1
        self.paths: tuple[str, str] | None = None
        self.laser = laser
        self.laser_path: str | None = None
        self._laser_fd = -1
        self._scan: LaserScan | None = None  # the simulator's latest
        self.streamer = Lds02Streamer(speed_degps=360.0 * scenario.sensors.laser.rate_hz)
        self.pause_laser = False
        self.corrupt_laser_every = corrupt_laser_every
        self.laser_packets_sent = 0
        self.windsonic = windsonic
        self.windsonic_path: str | None = None
        self._windsonic_fd = -1
        self.board_wind = board_wind
        self.pause_windsonic = False
        self.corrupt_windsonic_every = corrupt_windsonic_every
        self.windsonic_lines_sent = 0
        self._t0_s = 0.0
        self._last_hello_s = -math.inf
        self.ready = threading.Event()
        # held while the physics steps: a camera stream (camera_stream.py) reads the pose
        # and the plume in another thread under it
        self.physics_lock = threading.Lock()

    # ------------------------------------------------------------------ set-up
    def open(self) -> tuple[str, str]:
        """Reset the simulator (plume spin-up), create the ptys; the OpenCR's and the
        board's device paths (the laser's and the WindSonic's in their attributes)."""
        self._scan = self.env.reset(seed=self.seed, start_index=self.start_index).laser
        ends = []
        for _ in range(2 + self.laser + self.windsonic):
            near, far = os.openpty()
            tty.setraw(near)
            tty.setraw(far)
            os.set_blocking(near, False)
            self._fds += [near, far]  # keep `far` open: the pty lives between clients
            ends.append((near, os.ttyname(far)))
        (self._opencr_fd, opencr_path), (self._sensor_fd, sensors_path) = ends[:2]
        self.paths = (opencr_path, sensors_path)
        if self.laser:
            self._laser_fd, self.laser_path = ends[2]
        if self.windsonic:
            self._windsonic_fd, self.windsonic_path = ends[-1]
        self._t0_s = self.clock()
        return self.paths

    def close(self) -> None:
        for fd in self._fds:
            try:
                os.close(fd)
            except OSError:
                pass
        self._fds = []

    def __enter__(self) -> RobotEmulator:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ serving
    def serve(self, stop: threading.Event) -> None:
        """Answer the OpenCR and run the physics until `stop` is set: every control
        period of wall time, or in lockstep with the host on a SimulatedClock."""
        if self.paths is None:
            self.open()
        self.ready.set()
        if isinstance(self.clock, SimulatedClock):
            self._serve_lockstep(stop, self.clock)
            return
        next_tick_s = self.clock() + self.period_s
        self._send_hello(self.clock())
        while not stop.is_set():
            self._serve_ports(max(0.0, min(next_tick_s - self.clock(), 0.05)))
            now_s = self.clock()
            if now_s >= next_tick_s:
                self._tick(now_s)
                next_tick_s += self.period_s
                if next_tick_s < now_s:  # fell behind: skip ahead
                    next_tick_s = now_s + self.period_s

    def _serve_lockstep(self, stop: threading.Event, clock: SimulatedClock) -> None:
        """Simulated time (osl_lite/emulator/clock.py): the next physics step comes as soon
        as the host answered the last sample with a velocity write, or once the host says
        it is waiting (`clock.host_is_waiting()`: a paused device, a silent OpenCR id, a
        host starting up) and nothing it sent is still unread here; each step advances
        the clock by one control period."""
        self._send_hello(clock())
        clock.clear_waits()
        while not stop.is_set():
            self._serve_ports(0.0 if self._answered else self.idle_tick_wall_s)
            if self._answered or (clock.host_is_waiting() and not self._host_bytes_pending()):
                self._answered = False
                clock.advance(self.period_s)
                self._tick(clock())
                if self.after_tick is not None:
                    self.after_tick(clock())
                clock.clear_waits()  # after the step's writes: a later empty read saw them

    def _ports(self) -> list[int]:
        fds = [self._opencr_fd, self._sensor_fd] + ([self._laser_fd] if self.laser else [])
        if self.windsonic:
            fds.append(self._windsonic_fd)
        return fds

    def _host_bytes_pending(self) -> bool:
        """Has the host written something not read here yet (a request to answer first)?"""
        readable, _, _ = select.select(self._ports(), [], [], 0.0)
        return bool(readable)

    def _serve_ports(self, wait_s: float) -> None:
        """Answer what the host wrote, waiting at most wait_s [s, wall] for it."""
        readable, _, _ = select.select(self._ports(), [], [], wait_s)
        received = b""
        if self._opencr_fd in readable:
            received = self._read(self._opencr_fd)
            self._answer(received)
        for fd in readable:
            if fd != self._opencr_fd:
                received += self._read(fd)  # the host sends the board etc. nothing needed
        if received and isinstance(self.clock, SimulatedClock):
            self.clock.clear_waits()  # after the answers: a later empty read saw them

    def start_thread(self) -> tuple[threading.Thread, threading.Event]:
        """Serve in a daemon thread; returns it and the event that stops it."""
        stop = threading.Event()
        thread = threading.Thread(
            target=self.serve, args=(stop,), daemon=True, name="robot-emulator"
        )
        thread.start()
        self.ready.wait(5.0)
        return thread, stop

    # ------------------------------------------------------------------ OpenCR
    @staticmethod
    def _read(fd: int) -> bytes:
        try:
            return os.read(fd, 4096)
        except (BlockingIOError, OSError):
            return b""

    def _write(self, fd: int, data: bytes) -> None:
        try:
            os.write(fd, data)
        except (BlockingIOError, OSError):  # nobody reading and the pty buffer full: drop
            pass

    def _answer(self, data: bytes) -> None:
        now_s = self.clock()
        for packet in self.slave.decoder.feed(data):
            reply = self.slave.handle(packet, now_s)
            if (
                packet.instruction == dxl.INST_WRITE
                and len(packet.params) >= 2
                and struct.unpack_from("<H", packet.params)[0] == opencr.ADDR_CMD_VELOCITY
            ):
                self.velocity_writes += 1
                self._answered = True
                if self._sample_sent_s is not None:
                    self.latencies_s.append(now_s - self._sample_sent_s)
                    self._sample_sent_s = None
            if reply:
                self._write(self._opencr_fd, reply)

    # ------------------------------------------------------------------ physics
    def _tick(self, now_s: float) -> None:
        command = self.slave.command(now_s)
        with self.physics_lock:
            result = self.env.step(command)
        self.steps += 1
        robot = self.env.robot
        applied = robot.applied  # after the firmware limits; zero on a collision
        half_track_m = 0.5 * self.scenario.robot.limits.wheel_separation_m
        left_mps = applied.linear_mps - applied.angular_radps * half_track_m
        right_mps = applied.linear_mps + applied.angular_radps * half_track_m
        self._ticks[0] += left_mps * self.period_s * self.ticks_per_m
        self._ticks[1] += right_mps * self.period_s * self.ticks_per_m
        slave = self.slave
        slave.set("millis", int((now_s - self._t0_s) * 1000) & 0xFFFFFFFF)
        slave.set("present_position_left", _int32(self._ticks[0]))
        slave.set("present_position_right", _int32(self._ticks[1]))
        slave.set("present_velocity_left", int(round(left_mps / RPM_TO_MPS)))
        slave.set("present_velocity_right", int(round(right_mps / RPM_TO_MPS)))
        yaw = robot.pose.yaw_rad
        slave.set("orientation_w", math.cos(0.5 * yaw))
        slave.set("orientation_z", math.sin(0.5 * yaw))
        slave.set("gyro_z", applied.angular_radps)
        sx, sy = self.scenario.source_xy_m
        if (
            self.reached_source_s is None
            and math.hypot(robot.pose.x_m - sx, robot.pose.y_m - sy)
            <= self.scenario.success_radius_m
        ):
            self.reached_source_s = now_s - self._t0_s
        if now_s - self._last_hello_s >= HELLO_PERIOD_S:
            self._send_hello(now_s)
        if result.frame.laser is not None:
            self._scan = result.frame.laser
        if self.laser:
            self._send_laser(now_s)
        if self.windsonic and result.frame.wind is not None:
            self._send_windsonic(result.frame.wind)
        if not self.pause_sensors:
            self._send_sample(result.frame, now_s)

    # ------------------------------------------------------------------ sensor board
    def _board_ms(self, now_s: float) -> int:
        return int((now_s - self._t0_s) * 1000) & 0xFFFFFFFF

    def _send_hello(self, now_s: float) -> None:
        self._last_hello_s = now_s
        hello = proto.Hello(schema_fingerprint=self.fingerprint, sketch_version=SKETCH_VERSION)
        self._write(self._sensor_fd, proto.encode_message(hello))

    def _send_sample(self, frame, now_s: float) -> None:
        status_bits = 0
        if frame.wind is not None and self.board_wind:
            self._wind_seq = (self._wind_seq + 1) & 0xFF
            direction = (
                proto.WIND_FROM_BLANK
                if frame.wind.from_body_deg is None
                else frame.wind.from_body_deg % 360
            )
            self._wind = (min(0xFFFF, max(0, round(frame.wind.speed_mps * 100))), direction)
        if self._wind is None:
            status_bits |= proto.STATUS_WIND_STALE
            speed_cmps, direction = 0, proto.WIND_FROM_BLANK
        else:
            speed_cmps, direction = self._wind
        mq3_adc = int(frame.mq3_adc)
        if self.mq3_warming_adc:  # a sensor still warming: its reading creeps down
            creep = self.mq3_warming_adc * math.exp(-(now_s - self._t0_s) / self.mq3_warming_tau_s)
            mq3_adc = min(1023, max(0, round(mq3_adc + creep)))
        if mq3_adc in (0, 1023):
            status_bits |= proto.STATUS_MQ3_RAIL
        sample = proto.Sample(
            board_time_ms=self._board_ms(now_s),
            mq3_adc=mq3_adc,
            wind_speed_cmps=speed_cmps,
            wind_from_deg=direction,
            wind_seq=self._wind_seq,
            windsonic_status=0,
            status_bits=status_bits,
        )
        wire = proto.encode_message(sample)
        self.samples_sent += 1
        if self.corrupt_every and self.samples_sent % self.corrupt_every == 0:
            flipped = bytearray(wire)
            bit = (self.samples_sent * 7) % (8 * (len(wire) - 2))
            flipped[1 + bit // 8] ^= 1 << (bit % 8)  # a bit of the body, not a delimiter
            wire = GARBAGE + bytes(flipped)
        else:
            self._sample_sent_s = self.clock()
        self._write(self._sensor_fd, wire)

    # ------------------------------------------------------------------ laser
    def _send_laser(self, now_s: float) -> None:
        if self._scan is None:
            return
        packets = self.streamer.stream(self._scan, self.period_s, self._board_ms(now_s))
        if self.pause_laser:
            return
        wire = bytearray()
        for packet in packets:
            self.laser_packets_sent += 1
            if self.corrupt_laser_every and self.laser_packets_sent % self.corrupt_laser_every == 0:
                flipped = bytearray(packet)
                bit = (self.laser_packets_sent * 13) % (8 * len(packet))
                flipped[bit // 8] ^= 1 << (bit % 8)
                packet = bytes(flipped)
            wire += packet
        self._write(self._laser_fd, bytes(wire))

    # ------------------------------------------------------------------ WindSonic
    def _send_windsonic(self, wind) -> None:
        """One polar continuous line for the anemometer's new output."""
        if self.pause_windsonic:
            return
        direction = None if wind.from_body_deg is None else wind.from_body_deg % 360
        line = format_windsonic(min(wind.speed_mps, 999.99), direction)
        self.windsonic_lines_sent += 1
        every = self.corrupt_windsonic_every
        if every and self.windsonic_lines_sent % every == 0:
            flipped = bytearray(line)
            body_bits = 8 * (line.index(0x03) - 1)  # the bytes between STX and ETX
            bit = (self.windsonic_lines_sent * 5) % body_bits
            flipped[1 + bit // 8] ^= 1 << (bit % 8)
            line = bytes(flipped)
        self._write(self._windsonic_fd, line)

    # ------------------------------------------------------------------ inspection
    def torque_enabled(self) -> bool:
        return bool(self.slave.get("motor_torque_enable"))

    def velocity_command(self) -> tuple[int, int]:
        """(linear x, angular z) wire values now in the table (m/s x 100, rad/s x 100)."""
        return int(self.slave.get("cmd_linear_x")), int(self.slave.get("cmd_angular_z"))

    def true_pose(self) -> Pose:
        return self.env.robot.pose
