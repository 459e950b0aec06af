"""The site file: one robot's arena, how its search ends, and its commissioned sensors.

`osl-lite run --site site.toml` reads everything it needs of the place it runs in from
here, and nothing from the simulator (docs/configuration.md, "The site file", describes
each key; examples/site.toml is one):

| key            | what                                                              |
|----------------|-------------------------------------------------------------------|
| walls          | the arena's walls: a polygon [[x, y], ...] in the map frame [m]   |
| obstacles      | boxes and other obstacles: a list of polygons (default none)      |
| start_pose     | [x, y, yaw]: where the robot starts, in the map frame [m, m, rad] |
| time_limit_s   | the search ends "timeout" at this search time [s]                 |
| [end]          | how the search ends: rule = "known-source" (source_xy_m, radius_m)|
|                | or rule = "sensors" (odour_margin_adc, box_width_fraction, hold_s)|
| [commissioned] | written by `osl-lite commission`: the MQ-3's clean-air baseline,  |
|                | the anemometer at rest, what each device said, and when           |

A wrong key or value is a ConfigError whose one line names the key and what is valid,
as for `--config` (exit status 2). `read_site` checks the geometry too: the start pose's
robot disc and the known source lie inside the walls and outside every obstacle.

`write_commissioned` replaces the file's [commissioned] table and leaves every other
line as it was (comments included); the result is re-read and must say the same before
it replaces the file, atomically (osl_lite/outputs.py).

This module imports nothing of the simulator (tests/test_imports.py): the robot's
commands read it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from osl_lite.config import ControllerConfig, Declare, SearchArea, read_toml
from osl_lite.geometry import Polygon, polygon_from_value
from osl_lite.hw.commissioned import Commissioned
from osl_lite.hw.task import SearchTask
from osl_lite.outputs import write_text_atomic
from osl_lite.params import ConfigError, Params, key_text, override, param, show
from osl_lite.robot_geometry import DISC_RADIUS_M
from osl_lite.types import Pose

SITE_KEYS: tuple[str, ...] = (
    "walls",
    "obstacles",
    "start_pose",
    "time_limit_s",
    "end",
    "commissioned",
)
REQUIRED_KEYS: tuple[str, ...] = ("walls", "start_pose", "end")
END_RULES: tuple[str, ...] = ("known-source", "sensors")
SITE_FILE = "site file"  # how messages name it


@dataclass(frozen=True)
class KnownSource(Params):
    """[end] rule = "known-source": the search ends "found" within radius_m of the source,
    as both papers' labs score a run."""

    source_xy_m: tuple[float, float] = (0.0, 0.0)
    radius_m: float = param(0.9, "m", 0.05, 10.0, "[001] section 3.6: within 0.9 m")


# [end] rule = "sensors": the controller's own declaration rule (config.Declare: the MQ-3
# odour_margin_adc above the commissioned baseline and the plume box at least
# box_width_fraction of the image wide, both for hold_s). Needs the camera (run --camera).
SENSOR_RULE_KEYS: tuple[str, ...] = ("odour_margin_adc", "box_width_fraction", "hold_s")


@dataclass(frozen=True)
class Site:
    """A checked site file (see the module docstring)."""

    walls: Polygon
    start_pose: Pose
    end: KnownSource | Declare
    obstacles: tuple[Polygon, ...] = ()
    time_limit_s: float = 200.0
    commissioned: Commissioned | None = None

    def wall_polygon(self) -> Polygon:
        """The walls (the simulator's arenas have the same two methods)."""
        return self.walls

    def obstacle_polygons(self) -> tuple[Polygon, ...]:
        return self.obstacles

    def search_task(self, time_limit_s: float | None = None) -> SearchTask:
        """The search as the robot run sees it (osl_lite/hw/task.py)."""
        known = isinstance(self.end, KnownSource)
        return SearchTask(
            self.walls,
            self.end.source_xy_m if known else None,
            self.end.radius_m if known else 0.0,
            self.time_limit_s if time_limit_s is None else time_limit_s,
        )


# time_limit_s: its default, bounds and unit (a field, as the dataclasses' are)
TIME_LIMIT = param(200.0, "s", 1.0, 1e5, "[001] 200 s per run")


def read_site(path: str | Path) -> Site:
    """The site file at `path`, every key checked; ConfigError (one line, naming the key)."""
    data = read_toml(path, SITE_FILE)
    try:
        return site_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{SITE_FILE} {path}: {exc}") from None


def site_from_dict(data: dict[str, Any]) -> Site:
    """A Site from a parsed TOML table; ConfigError naming the key."""
    unknown = sorted(set(data) - set(SITE_KEYS))
    if unknown:
        raise ConfigError(
            f"unknown key '{key_text(unknown[0])}': valid keys are {', '.join(SITE_KEYS)}"
        )
    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing:
        raise ConfigError(
            f"missing {', '.join(missing)} (every site gives {', '.join(REQUIRED_KEYS)})"
        )
    walls = polygon_from_value(data["walls"], "walls")
    raw_obstacles = data.get("obstacles", [])
    if not isinstance(raw_obstacles, list):
        raise ConfigError(f"obstacles: expected a list of polygons, got {show(raw_obstacles)}")
    obstacles = tuple(
        polygon_from_value(value, f"obstacles[{i}]") for i, value in enumerate(raw_obstacles)
    )
    start_pose = _pose(data["start_pose"], "start_pose")
    time_limit_s = _number(data.get("time_limit_s", TIME_LIMIT.default), "time_limit_s", TIME_LIMIT)
    end = _end(data["end"])
    commissioned = None
    if "commissioned" in data:
        commissioned = _table(Commissioned(), data["commissioned"], "commissioned")
        for key in ("time_utc", "clean_air_adc"):
            if key not in data["commissioned"]:
                raise ConfigError(f"commissioned.{key}: missing (osl-lite commission writes it)")
    site = Site(walls, start_pose, end, obstacles, time_limit_s, commissioned)
    check_geometry(site)
    return site


def check_geometry(site: Site, robot_radius_m: float = DISC_RADIUS_M) -> None:
    """The start's robot disc and the known source in free space; each obstacle inside."""
    walls = site.walls
    for i, obstacle in enumerate(site.obstacles):
        for x, y in obstacle.vertices_m:  # on a wall is allowed: a box against it
            if not walls.contains_point(x, y) and float(walls.boundary_distance_m(x, y)) > 1e-6:
                raise ConfigError(
                    f"obstacles[{i}]: its vertex [{x:g}, {y:g}] lies outside the walls"
                )
    pose = site.start_pose
    if not _disc_free(site, pose.x_m, pose.y_m, robot_radius_m):
        raise ConfigError(
            f"start_pose [{pose.x_m:g}, {pose.y_m:g}, {pose.yaw_rad:g}]: a robot of radius "
            f"{robot_radius_m} m there is not inside the walls, clear of every obstacle"
        )
    if isinstance(site.end, KnownSource):
        x, y = site.end.source_xy_m
        if not _disc_free(site, x, y, 0.0):
            raise ConfigError(
                f"end.source_xy_m [{x:g}, {y:g}]: not inside the walls, outside the obstacles"
            )


def _disc_free(site: Site, x: float, y: float, radius_m: float) -> bool:
    if not site.walls.contains_point(x, y):
        return False
    if radius_m > 0.0 and float(site.walls.boundary_distance_m(x, y)) < radius_m:
        return False
    return not any(o.disc_touches(x, y, radius_m) for o in site.obstacles)


def _number(value: Any, key: str, f: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(
            f"{key}: expected a number in [{f.metadata['lo']}, {f.metadata['hi']}] "
            f"{f.metadata['unit']}, got {show(value)}"
        )
    if not f.metadata["lo"] <= value <= f.metadata["hi"]:
        raise ConfigError(
            f"{key} = {show(value)} is out of range: valid is [{f.metadata['lo']}, "
            f"{f.metadata['hi']}] {f.metadata['unit']}"
        )
    return float(value)


def _pose(value: Any, key: str) -> Pose:
    if (
        not isinstance(value, list)
        or len(value) != 3
        or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        )
    ):
        raise ConfigError(f"{key}: expected [x_m, y_m, yaw_rad], three numbers, got {show(value)}")
    return Pose(*(float(v) for v in value))


def _table(obj: Any, value: Any, key: str) -> Any:
    if not isinstance(value, dict):
        raise ConfigError(f"'{key}' is a section: give it as a [{key}] table")
    return override(obj, value, key + ".")


def _end(value: Any) -> KnownSource | Declare:
    if not isinstance(value, dict):
        raise ConfigError("'end' is a section: give it as an [end] table")
    rule = value.get("rule")
    if rule not in END_RULES:
        raise ConfigError(
            f"end.rule = {show(rule)}: valid are {', '.join(repr(r) for r in END_RULES)}"
        )
    rest = {k: v for k, v in value.items() if k != "rule"}
    if rule == "known-source":
        if "source_xy_m" not in rest:
            raise ConfigError("end.source_xy_m: missing (the known source [x_m, y_m])")
        return _table(KnownSource(), rest, "end")
    unknown = sorted(set(rest) - set(SENSOR_RULE_KEYS))
    if unknown:
        raise ConfigError(
            f"unknown key 'end.{key_text(unknown[0])}': with rule = \"sensors\" valid keys "
            f"are rule, {', '.join(SENSOR_RULE_KEYS)}"
        )
    return _table(Declare(rule="sensors"), rest, "end")


# ---------------------------------------------------------------------- the controller
def controller_config_for_site(
    site: Site, controller_overrides: dict[str, Any], clean_air_adc: float
) -> ControllerConfig:
    """The default controller for this site: the walls' bounding box as the planners'
    search area, the end rule as `declare`, the MQ-3's baseline as measured in clean air
    (the commissioned one, or --baseline-adc); then the user's [controller] overrides."""
    base = ControllerConfig()
    x_min, x_max, y_min, y_max = site.walls.bounds_m
    end = site.end
    if isinstance(end, KnownSource):
        declare = dataclasses.replace(
            base.declare,
            source_x_m=end.source_xy_m[0],
            source_y_m=end.source_xy_m[1],
            radius_m=end.radius_m,
        )
    else:
        declare = end
    base = dataclasses.replace(
        base,
        threshold=_checked(
            lambda: dataclasses.replace(base.threshold, clean_air_adc=round(clean_air_adc, 1)),
            "the clean-air baseline",
        ),
        declare=declare,
        area=_checked(lambda: SearchArea(x_min, x_max, y_min, y_max, base.area.margin_m), "walls"),
    )
    return override(base, controller_overrides, "controller.")


def _checked(make: Any, key: str) -> Any:
    try:
        return make()
    except ConfigError as exc:
        raise ConfigError(f"{key}: the controller cannot take it: {exc}") from None


# ---------------------------------------------------------------------- writing
def _number_text(value: float) -> str:
    return repr(float(value)) if not float(value).is_integer() else f"{float(value):.1f}"


def _points_text(polygon: Polygon) -> str:
    return (
        "["
        + ", ".join(f"[{_number_text(x)}, {_number_text(y)}]" for x, y in polygon.vertices_m)
        + "]"
    )


def site_toml(site: Site, header: str = "") -> str:
    """The site as a site file (no [commissioned] table: commissioning writes it)."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    lines += [
        "# the arena's walls in the robot's map frame [m]: vertices in order round the room",
        f"walls = {_points_text(site.walls)}",
        "# obstacles (boxes, furniture), each a polygon [m]",
        "obstacles = [",
        *(f"  {_points_text(o)}," for o in site.obstacles),
        "]",
        "# where the robot starts: x [m], y [m], yaw [rad]",
        "start_pose = ["
        + ", ".join(
            _number_text(v)
            for v in (site.start_pose.x_m, site.start_pose.y_m, site.start_pose.yaw_rad)
        )
        + "]",
        f"time_limit_s = {_number_text(site.time_limit_s)}",
        "",
        "[end]",
    ]
    end = site.end
    if isinstance(end, KnownSource):
        lines += [
            'rule = "known-source"',
            f"source_xy_m = [{_number_text(end.source_xy_m[0])}, {_number_text(end.source_xy_m[1])}]",
            f"radius_m = {_number_text(end.radius_m)}",
        ]
    else:
        lines += [
            'rule = "sensors"',
            f"odour_margin_adc = {_number_text(end.odour_margin_adc)}",
            f"box_width_fraction = {_number_text(end.box_width_fraction)}",
            f"hold_s = {_number_text(end.hold_s)}",
        ]
    return "\n".join(lines) + "\n"


def commissioned_toml(c: Commissioned) -> str:
    """The [commissioned] table (and [commissioned.devices]) as text."""
    lines = ["[commissioned]", "# written by osl-lite commission; run reads clean_air_adc"]
    for f in dataclasses.fields(c):
        value = getattr(c, f.name)
        if f.name == "devices":
            continue
        if isinstance(value, str):
            lines.append(f"{f.name} = {_string(value)}")
        elif isinstance(value, int):
            lines.append(f"{f.name} = {value}")
        else:
            lines.append(f"{f.name} = {_number_text(round(value, 3))}")
    lines.append("")
    lines.append("[commissioned.devices]")
    for f in dataclasses.fields(c.devices):
        lines.append(f"{f.name} = {_string(getattr(c.devices, f.name))}")
    return "\n".join(lines) + "\n"


def _string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)  # a TOML basic string is a JSON string


# a table's header line, [name] or [[name]] (an array's row [1, 2] has a comma or digits
# only, and is never taken for one: `write_commissioned` re-reads what it wrote anyway)
_TABLE_HEADER = re.compile(r"^\[\[?\s*([A-Za-z_][A-Za-z0-9_.-]*)\s*\]\]?\s*(#.*)?$")


def without_commissioned(text: str) -> str:
    """The file's text without its [commissioned] tables (everything else as it was)."""
    kept: list[str] = []
    inside = False
    for line in text.splitlines(keepends=True):
        match = _TABLE_HEADER.match(line.strip())
        if match:
            name = match.group(1)
            inside = name == "commissioned" or name.startswith("commissioned.")
        if not inside:
            kept.append(line)
    return "".join(kept)


def write_commissioned(path: Path, commissioned: Commissioned) -> None:
    """Replace the site file's [commissioned] table; every other line stays as it was."""
    original = path.read_text(encoding="utf-8")
    rest = without_commissioned(original).rstrip("\n")
    text = f"{rest}\n\n{commissioned_toml(commissioned)}"
    before = tomllib.loads(original)
    after = tomllib.loads(text)
    before.pop("commissioned", None)
    written = after.pop("commissioned", None)
    if before != after or _table(Commissioned(), written, "commissioned") != commissioned:
        raise ConfigError(
            f"{SITE_FILE} {path}: its [commissioned] table could not be replaced line by "
            "line (write it by hand, or remove it and commission again)"
        )
    site_from_dict({**after, "commissioned": written})  # the whole file still checks
    write_text_atomic(path, text)
