"""The controller's configuration: every tunable value with its unit, bounds and source.

Sources are tagged as in `reference/algorithms.md`: [001] the fusion paper, [lab] the
lab's public controller for it (SunzidHassan/23_fusion_cp, turtlebot_fusion_nav3.py),
[TB3] Turtlebot3 / OpenCR firmware values, [G] our own documented estimate; for the expert
methods of 000 (moth, bayes): [000] the learn-to-trace paper, [P] read in a paper of the same
lab (reference section 8), [R1]/[R2] reference sections 1 and 2 (the Farrell-Pang-Li and
Pang-Farrell papers as restated there), [R3] reference section 3 (the adaptive threshold
and MOX notes), [MAPIR] MAPIRlab's public port of the likelihood.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from osl_lite.inputs import InputError, read_bytes
from osl_lite.params import ConfigError, Params, key_text, override, param
from osl_lite.robot_geometry import DISC_RADIUS_M, WHEEL_SEPARATION_M

# Odour detectors by `threshold.kind`: baseline-and-noise (section 3.1) or exponential average.
THRESHOLD_KINDS: tuple[str, ...] = ("baseline-noise", "ema", "fixed")
# Obstacle-avoid by `obstacle.avoid`: 001's Algorithm 1, or the lab's turn on the spot.
AVOID_KINDS: tuple[str, ...] = ("algorithm-1", "turn-in-place", "turn-or-cross")
WIND_FRAMES: tuple[str, ...] = ("yaw-minus-reading", "reading-minus-yaw")
# How the source is declared (Declare.rule): near a known source, or by the sensors.
DECLARE_RULES: tuple[str, ...] = ("known-source", "sensors")


@dataclass(frozen=True)
class RobotLimits(Params):
    """Waffle Pi limits as the OpenCR firmware enforces them."""

    max_linear_mps: float = param(0.26, "m/s", 0.0, 1.0, "[TB3] spec sheet and teleop clamp")
    max_angular_radps: float = param(1.82, "rad/s", 0.0, 5.0, "[TB3] spec sheet")
    max_wheel_mps: float = param(0.2667, "m/s", 0.0, 1.0, "[TB3] ±337 x 0.229 rpm x 2pi x 0.033 m")
    wheel_separation_m: float = param(WHEEL_SEPARATION_M, "m", 0.05, 1.0, "[TB3] waffle_pi.yaml")
    command_step: float = param(0.01, "m/s or rad/s", 0.0, 0.1, "[TB3] int32(v x 100) on the wire")


@dataclass(frozen=True)
class Motion(Params):
    """Speeds and the heading controller. The paper's 0.5-0.6 m/s exceed the robot's 0.26."""

    cruise_mps: float = param(0.08, "m/s", 0.0, 0.26, "[lab] linear speed in every behaviour")
    heading_gain_radps_per_deg: float = param(0.03, "rad/s/deg", 0.0, 1.0, "[lab] pid_heading")
    heading_rate_cap_radps: float = param(0.3, "rad/s", 0.0, 1.82, "[lab] pid_heading clip")
    avoid_turn_radps: float = param(0.5, "rad/s", 0.0, 1.82, "[001] Algorithm 1")
    avoid_reverse_mps: float = param(0.08, "m/s", 0.0, 0.26, "[G] 001 says 0.5, above the limit")
    vision_turn_radps: float = param(0.5, "rad/s", 0.0, 1.82, "[001] equation 2")
    # psi_c = phi + crosswind_offset_deg (001 eq. 1: +90); the lab's code heads the other way
    # across the wind (its vision-only runs cross upward: docs/lab.md)
    crosswind_offset_deg: float = param(90.0, "deg", -180.0, 180.0, "[001] eq. 1; [lab] -90")
    # The moth and bayes methods (000's experts) drive at the speed of the 000 lab.
    trace_cruise_mps: float = param(0.15, "m/s", 0.0, 0.26, "[P] reference 8: 0.15 m/s")
    # Above this heading error the 000 experts turn on the spot instead of arcing (a
    # 180 deg reversal at 0.15 m/s and 0.3 rad/s would sweep a 1 m circle in a 4 m arena).
    trace_turn_in_place_deg: float = param(90.0, "deg", 0.0, 180.0, "[G]")


@dataclass(frozen=True)
class Threshold(Params):
    """Adaptive concentration threshold, reference/algorithms.md section 3.1 [G]."""

    baseline_tau_s: float = param(30.0, "s", 0.1, 3600.0, "[G] section 3.1")
    noise_tau_s: float = param(30.0, "s", 0.1, 3600.0, "[G] section 3.1")
    kappa: float = param(3.0, "", 0.0, 20.0, "[G] section 3.1")
    min_margin_adc: float = param(20.0, "ADC counts", 0.0, 1023.0, "[G] 2 % of 10-bit full scale")
    release_fraction: float = param(0.5, "", 0.0, 1.0, "[G] hysteresis, section 3.1")
    warmup_s: float = param(2.0, "s", 0.0, 60.0, "[G] baseline learnt before detections count")
    # MQ sensors are commissioned by reading them in clean air (that is how R0 is found).
    # Given, the baseline starts there and no warm-up is needed; None = learn it at start.
    clean_air_adc: float | None = param(
        None, "ADC counts", 0.0, 1023.0, "commissioning: the reading in clean air"
    )
    kind: str = param("baseline-noise", "", None, None, "[G] section 3.1; 'ema' = section 8")
    ema_weight: float = param(0.5, "", 0.0, 0.99, "[S] Chen & Huang 2020 k, section 8")
    fixed_adc: float = param(500.0, "ADC counts", 0.0, 1023.0, "[lab] kind 'fixed': chmThr")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.kind not in THRESHOLD_KINDS:
            valid = ", ".join(THRESHOLD_KINDS)
            raise ConfigError(f"kind = {self.kind!r} is not a threshold kind: valid are {valid}")


@dataclass(frozen=True)
class Obstacle(Params):
    threshold_m: float = param(0.75, "m", 0.1, 8.0, "[001] Algorithm 1 thr")
    beam_halfwidth_deg: float = param(2.0, "deg", 0.0, 10.0, "[G] beams within ± of the angle")
    # A 0.22 m disc meets a wall unseen by a ±h front sector when it approaches at less than
    # asin(0.22 / thr) = 17 deg; Algorithm 1 then drives on. 30 deg leaves a margin.
    front_halfwidth_deg: float = param(30.0, "deg", 0.0, 90.0, "[G] laser[0] read as a sector")
    # Which beams raise obstacle_near, each below its own distance (0 = that pair never
    # does). 001: "any of the five angles" below thr. Algorithm 1 only differs from going
    # straight when laser[0] is blocked, so a side-only obstacle holds the robot on its
    # heading: along a wall closer than ~0.53 m (where laser[45] < 0.75 m) it is held
    # there for as long as the wall lasts (docs/departures.md). Algorithm 1 keeps thr.
    guard_diagonal_m: float = param(0.75, "m", 0.0, 8.0, "[001] laser[45], laser[315] < thr")
    guard_side_m: float = param(0.5, "m", 0.0, 8.0, "[lab] ranges[60]/[180] < 0.5")
    # fusion-bayes's avoid-close row (docs/fusion-bayes.md): Algorithm 1 only where a wall is
    # close, so that the navigation rows steer along walls that are merely near; the
    # experts' collision guard (clear-path, above it) catches what Algorithm 1 then misses.
    close_diagonal_m: float = param(0.5, "m", 0.0, 8.0, "[G] fusion-bayes: laser[45], [315]")
    close_side_m: float = param(0.3, "m", 0.0, 8.0, "[G] fusion-bayes: laser[90], [270]")
    # Turn one way per blockage (the lab rotates "until clear"); false = Algorithm 1 re-reads
    # the beams on every scan and can flip-flop in front of a box face.
    latch_turn: bool = param(True, "", None, None, "[lab] rotate until the front is clear")
    # The lab's controller (turtlebot_fusion_nav3.py) reads two more beams, +-22.5 deg, for
    # the flag, and avoids by turning on the spot (docs/lab.md). 0 m = that pair never does.
    guard_narrow_deg: float = param(22.5, "deg", 0.0, 90.0, "[lab] scan indices 15, 225")
    guard_narrow_m: float = param(0.0, "m", 0.0, 8.0, "[lab] 1.0: ranges[15]/[225] < 1.0")
    # The LDS driver reports a beam without a return as 0 m, and the lab's code compares it
    # as a range: false = no return is nothing seen (+inf), true = it reads 0 m.
    no_return_reads_zero: bool = param(False, "", None, None, "[lab] raw ranges compared")
    avoid: str = param(
        "algorithm-1", "", None, None, "algorithm-1 [001], turn-in-place or turn-or-cross [lab]"
    )
    # turn-in-place: turn at motion.avoid_turn_radps toward the clearer of +-turn_beam_deg,
    # until the front reads more than clear_front_m and both turn beams more than clear_turn_m.
    # turn-or-cross (the lab's code as written): for as long as a guard beam fires, head
    # across the wind toward the clearer turn beam when the front and both turn beams are
    # clear, else turn on the spot (left when the left turn beam > clear_front_m, else right
    # when the right one is, else toward the clearer)
    turn_beam_deg: float = param(37.5, "deg", 0.0, 90.0, "[lab] scan indices 25, 215")
    clear_front_m: float = param(0.8, "m", 0.0, 8.0, "[lab] ranges[0] > 0.8")
    clear_turn_m: float = param(0.6, "m", 0.0, 8.0, "[lab] ranges[25], ranges[215] > 0.6")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.avoid not in AVOID_KINDS:
            valid = ", ".join(AVOID_KINDS)
            raise ConfigError(f"avoid = {self.avoid!r} is not an avoid kind: valid are {valid}")


@dataclass(frozen=True)
class Wind(Params):
    """How an anemometer reading (FROM, clockwise in the body frame) becomes a world angle.

    yaw-minus-reading: from_world = yaw - reading, the rotation (osl_lite/wind_convention.py).
    reading-minus-yaw: the fusion lab's code, globalWindDir = localWindDir - rotEulerDegree;
    with the WindSonic's clockwise reading that is the world angle mirrored about the map's
    x axis, and the robot's own motion then steers it differently (docs/lab.md).
    """

    world_from_reading: str = param(
        "yaw-minus-reading", "", None, None, "yaw-minus-reading [V]; [lab] reading-minus-yaw"
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.world_from_reading not in WIND_FRAMES:
            valid = ", ".join(WIND_FRAMES)
            raise ConfigError(
                f"world_from_reading = {self.world_from_reading!r} is not a conversion: "
                f"valid are {valid}"
            )


@dataclass(frozen=True)
class Detection(Params):
    """How long a detection stays valid after the sample that made it."""

    vision_hold_s: float = param(1.0, "s", 0.0, 30.0, "[001] one processed frame per 30 at 30 fps")
    # The lab's controller never clears its plume box: once seen, vision for the whole run.
    vision_hold_run: bool = param(False, "", None, None, "[lab] the last box is kept")
    odour_hold_s: float = param(1.0, "s", 0.0, 30.0, "[G] bridges dips between MOX samples")


@dataclass(frozen=True)
class Declare(Params):
    """How the controller declares the source. rule "known-source": by proximity to a known
    source, as 001 scores a run (benchmarking); rule "sensors": when, for hold_s without a
    break, the MQ-3 reads odour_margin_adc above threshold.clean_air_adc and the plume box
    is at least box_width_fraction of the image wide (a site's [end], osl_lite/site.py)."""

    source_x_m: float | None = param(None, "m", -1e3, 1e3, "scenario")
    source_y_m: float | None = param(None, "m", -1e3, 1e3, "scenario")
    radius_m: float = param(0.9, "m", 0.0, 10.0, "[001] section 3.6")
    rule: str = param("known-source", "", None, None, "site [end] rule")
    odour_margin_adc: float = param(
        100.0, "ADC counts", 1.0, 1023.0, "[G] 10 % of full scale; tests/test_site.py"
    )
    box_width_fraction: float = param(
        0.4, "", 0.05, 1.0, "[G] the plume fills the view; tests/test_site.py"
    )
    hold_s: float = param(0.5, "s", 0.0, 60.0, "[G] 5 steps at 10 Hz; tests/test_site.py")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.rule not in DECLARE_RULES:
            valid = ", ".join(DECLARE_RULES)
            raise ConfigError(f"rule = {self.rule!r} is not a declaration rule: valid are {valid}")


@dataclass(frozen=True)
class SearchArea(Params):
    """The search area the planners know (the lab's arena); the trial runner sets it from
    the scenario, as it sets the declared source."""

    x_min_m: float = param(-2.5, "m", -1e3, 1e3, "[000] 9 x 4 m; design.md placement")
    x_max_m: float = param(1.5, "m", -1e3, 1e3, "[000] 9 x 4 m; design.md placement")
    y_min_m: float = param(-1.0, "m", -1e3, 1e3, "[000] 9 x 4 m; design.md placement")
    y_max_m: float = param(8.0, "m", -1e3, 1e3, "[000] 9 x 4 m; design.md placement")
    margin_m: float = param(0.5, "m", 0.0, 5.0, "[G] waypoints kept this far inside the walls")

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (
            self.x_min_m + 2 * self.margin_m < self.x_max_m
            and self.y_min_m + 2 * self.margin_m < self.y_max_m
        ):
            raise ConfigError("search area: min + 2 margin must be below max on both axes")


@dataclass(frozen=True)
class Moth(Params):
    """The moth-inspired method (reference 1.1, 8): surge, cast, bow-tie, sweep; and the
    settings of the senses both experts read, which Perception computes for them
    (perception/bout.py, perception/path_guard.py): bout events and the collision guard."""

    lost_plume_s: float = param(2.5, "s", 0.1, 60.0, "[R1][G] lambda v = 0.3-0.5 m at 0.15 m/s")
    offset_deg: float = param(0.0, "deg", 0.0, 45.0, "[R1] beta; the lab's code uses 0")
    cast_leg_m: float = param(0.5, "m", 0.05, 5.0, "[G] first leg's offset from the LDP")
    cast_legs: int = param(4, "legs", 1, 20, "[G] legs i = 0.. of offset cast_leg_m (1 + i)")
    cast_upwind_m: float = param(0.0, "m", -5.0, 5.0, "[P] reference 8 L_u; 0 = centred")
    bowtie_corner_m: float = param(1.5, "m", 0.1, 10.0, "[P] reference 8 K = 2 m, scaled [G]")
    bowtie_angle_deg: float = param(45.0, "deg", 1.0, 89.0, "[P] reference 8 theta = 45 deg")
    bowtie_patterns: int = param(1, "patterns", 0, 20, "[G] N_fail before find-plume again")
    reach_m: float = param(0.25, "m", 0.01, 5.0, "[G] a waypoint counts as reached")
    leg_slack: float = param(2.0, "", 1.0, 10.0, "[G] a leg times out at slack x length / v")
    sweep_upwind_deg: float = param(20.0, "deg", 0.0, 89.0, "[lab] find zigzag 70/110 deg")
    # The bout detector of both experts (perception/bout.py): a rising bout of the reading.
    bout_window_s: float = param(0.5, "s", 0.1, 10.0, "[R3] 3.1 slope filtered over 0.5 s")
    bout_noise_adc: float = param(
        2.0, "ADC counts", 0.0, 100.0, "[G] MQ-3 read noise sigma, 0.2 % of 10-bit full scale"
    )
    bout_kappa: float = param(3.0, "", 0.0, 20.0, "[G] g_th = kappa sigma_slope, as 3.1's kappa")
    bout_events: bool = param(
        True, "", None, None, "moth's d_k: bouts (true) or the level detector (false)"
    )
    # The collision guard of both experts (perception/path_guard.py).
    guard_radius_m: float = param(DISC_RADIUS_M, "m", 0.0, 2.0, "[TB3] OpenCR waffle robot radius")
    guard_ahead_m: float = param(
        0.15, "m", 0.0, 2.0, "[G] 0.15 m/s x (0.2 s scan + 0.1 s step) + 0.1 m"
    )
    guard_laser_x_m: float = param(-0.064, "m", -1.0, 1.0, "[V] base_scan in the URDF")


@dataclass(frozen=True)
class Bayes(Params):
    """The Bayesian source-likelihood map (reference 2) and its navigation (2.4)."""

    cell_m: float = param(0.1, "m", 0.02, 2.0, "[R2] 2.5 default grid")
    window_s: float = param(30.0, "s", 1.0, 300.0, "[MAPIR] 30 wind samples of 1 s")
    period_s: float = param(1.0, "s", 0.1, 10.0, "[MAPIR] delta t_w = 1 s")
    diffusivity_m2ps: float = param(0.02, "m^2/s", 1e-4, 1.0, "[R2] 2.5 K = 0.01-0.05")
    efficiency: float = param(0.9, "", 0.01, 1.0, "[MAPIR] mu = 0.9")
    floor_nats: float = param(20.0, "nats", 1.0, 30.0, "[G] P >= e^-F max P (2.3 safeguard)")
    false_hit: float = param(1e-3, "per update", 1e-9, 0.5, "[G] detector false alarms")
    confident_factor: float = param(3.0, "x 1/N", 1.0, 1e6, "[R2] 2.4: go when max P >= 3/N")
    release_area_m2: float = param(
        0.25, "m^2", 0.0, 100.0, "[P] reference 8: A = Lx Ly, the lab's 0.5 x 0.5 m cells"
    )
    # Find-plume before the map is confident (reference 2.4), as moth's.
    sweep_upwind_deg: float = param(20.0, "deg", 0.0, 89.0, "[lab] find zigzag 70/110 deg")
    # fusion-bayes's map-guided sweep (planners/map_sweep.py): cells this near the path are
    # explored. A source there would have been met: the plume is narrow at its start.
    explored_radius_m: float = param(
        0.5, "m", 0.0, 5.0, "[G] fusion-bayes: a source this near the path is met"
    )
    bout_events: bool = param(
        True, "", None, None, "bayes' d_k: bouts (true) or the level detector (false)"
    )


@dataclass(frozen=True)
class LoopTiming(Params):
    rate_hz: float = param(10.0, "Hz", 0.5, 200.0, "[G] design.md; the sensors update at 4 Hz")


@dataclass(frozen=True)
class ControllerConfig:
    limits: RobotLimits = field(default_factory=RobotLimits)
    motion: Motion = field(default_factory=Motion)
    threshold: Threshold = field(default_factory=Threshold)
    obstacle: Obstacle = field(default_factory=Obstacle)
    wind: Wind = field(default_factory=Wind)
    detection: Detection = field(default_factory=Detection)
    declare: Declare = field(default_factory=Declare)
    loop: LoopTiming = field(default_factory=LoopTiming)
    area: SearchArea = field(default_factory=SearchArea)
    moth: Moth = field(default_factory=Moth)
    bayes: Bayes = field(default_factory=Bayes)


# The top-level tables of a --config file. One file serves `sim`, `trials`, `experiment`,
# `emulate` and `run`: [robot] is read only where there is a robot, but checked everywhere,
# so a file that passes `sim` passes `run`.
SECTIONS: tuple[str, ...] = ("controller", "scenario", "robot")

# Keys a file may not set, and why (the message says it).
NOT_FROM_FILE: dict[str, str] = {
    "scenario.id": "the id names a registered setup and labels every result, so a changed "
    "setup would be reported under the original's name; choose the scenario with --scenario",
    "controller.loop.rate_hz": "the control rate is 1 / scenario.control_period_s, the period "
    "the simulator and the robot loop step at; set scenario.control_period_s instead",
}

MAX_CONFIG_BYTES = 1 << 20  # a configuration is a few hundred bytes; 1 MiB is not one


@dataclass(frozen=True)
class ConfigFile:
    """The three tables of a --config file, as written (each a dict, possibly empty).

    `read_config` has checked the shape, the forbidden keys and the [controller] values;
    [scenario] is checked against the scenario it overrides (`trials.resolve_scenario`),
    [robot] against the robot's parameters where the command reads it."""

    controller: dict[str, Any] = field(default_factory=dict)
    scenario: dict[str, Any] = field(default_factory=dict)
    robot: dict[str, Any] = field(default_factory=dict)


def read_toml(path: str | Path, what: str = "config file") -> dict[str, Any]:
    """Read a TOML file; any reason it cannot be read is a ConfigError with the reason
    (`what` names the file in it: "config file", "site file")."""
    if not os.path.lexists(path):
        raise ConfigError(f"{what} not found: {path}")
    if os.path.isdir(path):
        raise ConfigError(f"{what} {path} is a directory, expected a TOML file")
    try:  # a regular file (a FIFO is never opened), at most MAX_CONFIG_BYTES
        raw = read_bytes(path, f"TOML {what}", MAX_CONFIG_BYTES)
    except InputError as exc:
        raise ConfigError(str(exc)) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{what} {path} is not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset "
            f"{exc.start}): TOML files are UTF-8"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{what} {path} is not valid TOML: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{what} {path} nests arrays or tables too deeply") from None
    except ValueError as exc:  # an integer of more digits than Python converts (4300)
        raise ConfigError(f"{what} {path} is not a usable TOML file: {exc}") from None


def split_config(data: dict[str, Any]) -> ConfigFile:
    """The [controller], [scenario] and [robot] tables, each checked to be a table, and
    no key that may not be set from a file."""
    unknown = set(data) - set(SECTIONS)
    if unknown:
        raise ConfigError(
            f"unknown top-level key '{key_text(min(unknown))}': valid are {', '.join(SECTIONS)}"
        )
    for name in SECTIONS:
        if name in data and not isinstance(data[name], dict):
            raise ConfigError(f"'{name}' is a section: give it as a [{name}] table")
    for dotted, why in NOT_FROM_FILE.items():
        table: Any = data
        for part in dotted.split("."):
            table = table.get(part) if isinstance(table, dict) else None
        if table is not None:
            raise ConfigError(f"{dotted} may not be set from a file: {why}")
    return ConfigFile(**{name: data.get(name, {}) for name in SECTIONS})


def split_sections(data: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The [controller] and [scenario] tables of a config file (see `split_config`)."""
    config = split_config(data)
    return config.controller, config.scenario


def read_config(path: str | Path) -> ConfigFile:
    """A --config file, read and split, its [controller] values checked."""
    config = split_config(read_toml(path))
    load_controller_config(config.controller)  # fail now, naming the key
    return config


def load_controller_config(data: dict[str, Any]) -> ControllerConfig:
    return override(ControllerConfig(), data, "controller.")
