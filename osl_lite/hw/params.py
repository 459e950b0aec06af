"""Parameters of the robot I/O, typed and bounded like osl_lite/config.py.

Kept apart from the controller's configuration: these describe the hardware link, not
the search.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from osl_lite.params import ConfigError, Params, param
from osl_lite.robot_geometry import TICK_TO_RAD, WHEEL_RADIUS_M, WHEEL_SEPARATION_M

# Where the pose comes from: wheel odometry with the IMU's yaw, or wheel odometry alone.
POSE_SOURCES: tuple[str, ...] = ("wheels+imu", "wheels")


@dataclass(frozen=True)
class OpenCrParams(Params):
    """The Turtlebot3 Waffle Pi's OpenCR and its wheels (reference/algorithms.md 6.1, 6.3)."""

    dxl_id: int = param(200, "", 0, 252, "[TB3] ID_DXL_SLAVE")
    wheel_radius_m: float = param(WHEEL_RADIUS_M, "m", 0.01, 0.2, "[TB3] waffle_pi.yaml")
    wheel_separation_m: float = param(WHEEL_SEPARATION_M, "m", 0.05, 1.0, "[TB3] waffle_pi.yaml")
    tick_to_rad: float = param(TICK_TO_RAD, "rad/tick", 1e-5, 0.1, "[TB3] joint_state.hpp")
    heartbeat_period_s: float = param(0.1, "s", 0.01, 0.4, "[TB3] node; firmware times out at 0.5")
    read_period_s: float = param(0.05, "s", 0.01, 1.0, "[TB3] node; osl-lite reads once a step")
    reply_timeout_s: float = param(0.05, "s", 0.001, 1.0, "[G] a pty reply takes 0.3-3 ms")
    retries: int = param(2, "", 0, 10, "[G] bounded: a lost reply is retried this often")
    pose_source: str = param("wheels+imu", "", None, None, "[TB3] the node's use_imu default")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.pose_source not in POSE_SOURCES:
            valid = ", ".join(POSE_SOURCES)
            raise ConfigError(f"pose_source = {self.pose_source!r}: valid are {valid}")


@dataclass(frozen=True)
class SafetyParams(Params):
    """When the robot run stops itself (osl_lite/hw/safety.py)."""

    stale_sensor_s: float = param(0.5, "s", 0.05, 10.0, "[G] 5 missed samples of the 10 Hz board")
    arena_margin_m: float = param(0.3, "m", 0.0, 5.0, "[G] pose estimate this far past a wall")
    hello_timeout_s: float = param(2.5, "s", 0.1, 30.0, "[G] the board says hello every 1 s")
    # The laser (--laser): no whole revolution for this long stops the run; 5 Hz = 0.2 s each.
    stale_laser_s: float = param(0.6, "s", 0.1, 10.0, "[G] 3 revolutions of a 5 Hz LDS-02")
    laser_start_timeout_s: float = param(
        3.0, "s", 0.2, 30.0, "[G] first revolution at start, spin-up included"
    )
    # A WindSonic on its own port (--windsonic): no good line for this long stops the run.
    stale_windsonic_s: float = param(
        2.0, "s", 0.3, 30.0, "[G] as the board sketch's WIND_STALE_MS; 2 outputs at 1 Hz"
    )
    windsonic_start_timeout_s: float = param(
        5.0, "s", 0.2, 30.0, "[G] first good line at start; 0.25 Hz is 4 s"
    )


# What a Gill WindSonic can be set to, baud rates and framings [G: the manual's
# configuration options as remembered, not checked against 1405-PS-0019].
WINDSONIC_BAUDS: tuple[int, ...] = (1200, 2400, 4800, 9600, 19200, 38400)
WINDSONIC_FRAMINGS: tuple[str, ...] = ("8N1", "8E1", "8O1")


@dataclass(frozen=True)
class WindSonicPortParams(Params):
    """A WindSonic wired to the Pi (--windsonic): its serial settings."""

    baud: int = param(9600, "bit/s", 1200, 38400, "[V] Gill default, as the board sketch")
    framing: str = param("8N1", "", None, None, "[V] Gill default: 8 data bits, no parity, 1 stop")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.baud not in WINDSONIC_BAUDS:
            valid = ", ".join(str(b) for b in WINDSONIC_BAUDS)
            raise ConfigError(f"baud = {self.baud}: valid are {valid}")
        if self.framing not in WINDSONIC_FRAMINGS:
            valid = ", ".join(WINDSONIC_FRAMINGS)
            raise ConfigError(f"framing = {self.framing!r}: valid are {valid}")


@dataclass(frozen=True)
class RunRecordParams(Params):
    """Where each run's record goes (osl_lite/hw/run_records.py): one folder per run under
    --out, the oldest removed once there are more than keep_runs."""

    keep_runs: int = param(
        100, "runs", 1, 100_000, "[G] about 100 MB of step logs at 10 Hz, 10 min each"
    )


@dataclass(frozen=True)
class CommissioningParams(Params):
    """How `osl-lite commission` judges the MQ-3's window (osl_lite/hw/commission.py), and
    how long `osl-lite run` trusts the baseline it wrote."""

    # A warm sensor wanders: the simulator's MQ-3 (2 counts per sqrt(min), sim/sensors/mq3.py)
    # gives a least-squares slope of about 2 counts/min over a 60 s window; one still
    # warming creeps by tens of counts a minute. The slope must also stand out of the
    # window's noise (min_drift_t times its standard error) to count.
    max_drift_adc_per_min: float = param(
        6.0, "ADC counts/min", 0.01, 100.0, "[G] 3x a warm MQ-3's wander over 60 s"
    )
    min_drift_t: float = param(3.0, "", 0.0, 100.0, "[G] slope / its standard error")
    min_sample_fraction: float = param(
        0.8, "", 0.1, 1.0, "[G] of the window's 10 Hz samples, else the board is faulty"
    )
    max_age_h: float = param(
        24.0, "h", 0.01, 8760.0, "[G] an MOX baseline follows the day's humidity and heat"
    )


@dataclass(frozen=True)
class RobotIoParams:
    """The [robot] section of a config file: [robot.opencr], [robot.safety],
    [robot.windsonic], [robot.records] and [robot.commissioning]."""

    opencr: OpenCrParams = field(default_factory=OpenCrParams)
    safety: SafetyParams = field(default_factory=SafetyParams)
    windsonic: WindSonicPortParams = field(default_factory=WindSonicPortParams)
    records: RunRecordParams = field(default_factory=RunRecordParams)
    commissioning: CommissioningParams = field(default_factory=CommissioningParams)
