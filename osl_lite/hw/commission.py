"""Commissioning: check every device, then read the MQ-3 in clean air and the anemometer
at rest for a window, for the site file's [commissioned] table (`osl-lite commission`).

    open each port -> OpenCR: PING (model, firmware; torque is never touched)
                   -> sensor board: its Hello (sketch version, protocol fingerprint)
                   -> laser (--laser): a first revolution, then revolutions per second
                   -> WindSonic (--windsonic): a first good line, lines per second, status
                   -> camera (--camera): frames per second, detection passes, boxes
    -> window of `seconds`: every board sample's MQ-3 reading, every new wind reading
    -> the MQ-3's mean, spread (standard deviation) and drift (least-squares slope)

The baseline is refused while the sensor is still warming: an MOX sensor's reading creeps
for minutes after power-up, so a drift (the readings' least-squares slope) above
[robot.commissioning] max_drift_adc_per_min, and clear of the window's noise (more than
min_drift_t of its standard errors), means the mean is not yet the clean-air reading. A
window of a few seconds cannot tell a warming sensor from noise: the default is 60 s. It is refused too
when the window holds too few samples or a reading on a rail (0 or 1023).

Every device is checked whatever another one did, and each says what it found; the
result is `ok` only when every device given and the MQ-3 passed. Only then does the
caller write the table (osl_lite/site.py, `write_commissioned`). `clock` [s] is the one
every link reads: the emulator's SimulatedClock in tests.
"""

from __future__ import annotations

import datetime as dt
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from osl_lite.hw.commissioned import Commissioned, CommissionedDevices
from osl_lite.hw.lds02.decoder import BAUD as LASER_BAUD
from osl_lite.hw.lds02.link import LaserLink, LaserSilent
from osl_lite.hw.opencr import control_table as opencr
from osl_lite.hw.opencr.dynamixel import StatusError
from osl_lite.hw.opencr.master import DxlMaster, DxlTimeout
from osl_lite.hw.params import RobotIoParams
from osl_lite.hw.sensor_board import protocol as proto
from osl_lite.hw.sensor_board.link import BoardSilent, SensorBoardLink, wind_from_sample
from osl_lite.hw.transport import DeviceDisconnected, DevicePort, PortError, open_port
from osl_lite.hw.windsonic.link import WindSonicLink, WindSonicSilent

if TYPE_CHECKING:  # the camera brings OpenCV and onnxruntime: imported only with --camera
    from osl_lite.hw.camera import CameraVision

NOT_CONNECTED = "not connected"
SAMPLE_RATE_HZ = 10.0  # the board's stream (firmware_protocol/sensor_board)


@dataclass
class DeviceCheck:
    """One device: did it pass, and what it said (or why not), in one line."""

    name: str
    ok: bool
    found: str


@dataclass
class MqWindow:
    """The MQ-3 and the anemometer over the window."""

    samples: int = 0
    mean_adc: float = math.nan
    spread_adc: float = math.nan
    drift_adc_per_min: float = math.nan
    railed: int = 0
    wind_samples: int = 0
    wind_mean_mps: float = math.nan
    refused: str = ""  # why the baseline is refused ("" when it is taken)


@dataclass
class CommissionReport:
    devices: list[DeviceCheck] = field(default_factory=list)
    mq3: MqWindow = field(default_factory=MqWindow)
    seconds: float = 0.0
    time_utc: str = ""

    @property
    def ok(self) -> bool:
        return all(d.ok for d in self.devices) and not self.mq3.refused

    def device(self, name: str) -> DeviceCheck | None:
        return next((d for d in self.devices if d.name == name), None)

    def commissioned(self) -> Commissioned:
        """The [commissioned] table of a report that is ok."""
        assert self.ok, "only a passed commissioning is written"
        found = {d.name: d.found for d in self.devices}
        m = self.mq3
        return Commissioned(
            time_utc=self.time_utc,
            seconds=self.seconds,
            samples=m.samples,
            clean_air_adc=round(m.mean_adc, 2),
            clean_air_spread_adc=round(m.spread_adc, 3),
            clean_air_drift_adc_per_min=round(m.drift_adc_per_min, 3),
            wind_at_rest_mps=0.0 if math.isnan(m.wind_mean_mps) else round(m.wind_mean_mps, 3),
            wind_samples=m.wind_samples,
            devices=CommissionedDevices(
                opencr=found["opencr"],
                sensor_board=found["sensor_board"],
                laser=found.get("laser", NOT_CONNECTED),
                windsonic=found.get("windsonic", NOT_CONNECTED),
                camera=found.get("camera", NOT_CONNECTED),
            ),
        )

    def lines(self) -> list[str]:
        """What each device found and the MQ-3's figures, one line each."""
        out = [f"{d.name}: {'ok' if d.ok else 'FAILED'}: {d.found}" for d in self.devices]
        m = self.mq3
        if m.samples:
            out.append(
                f"mq3: {m.samples} samples over {self.seconds:g} s: clean air {m.mean_adc:.1f} "
                f"ADC counts, spread {m.spread_adc:.2f}, drift {m.drift_adc_per_min:+.2f} "
                f"counts/min"
            )
        if m.wind_samples:
            out.append(
                f"anemometer at rest: {m.wind_mean_mps:.3f} m/s over {m.wind_samples} outputs"
            )
        if m.refused:
            out.append(f"mq3: baseline REFUSED: {m.refused}")
        return out


def mq3_statistics(times_s: list[float], adc: list[float]) -> tuple[float, float, float, float]:
    """(mean, standard deviation, least-squares slope, the slope's standard error) of the
    readings; the slope and its error in counts/min. At least 3 readings."""
    n = len(adc)
    mean = sum(adc) / n
    spread = math.sqrt(sum((a - mean) ** 2 for a in adc) / (n - 1))
    t_mean = sum(times_s) / n
    stt = sum((t - t_mean) ** 2 for t in times_s)
    slope = sum((t - t_mean) * (a - mean) for t, a in zip(times_s, adc, strict=True)) / stt
    # se(b) = sqrt(sum r^2 / (n - 2) / S_tt), r the residuals of the fitted line
    residual2 = sum(
        (a - mean - slope * (t - t_mean)) ** 2 for t, a in zip(times_s, adc, strict=True)
    )
    error = math.sqrt(residual2 / (n - 2) / stt)
    return mean, spread, 60.0 * slope, 60.0 * error


def commission(
    opencr_url: str,
    sensors_url: str,
    seconds: float,
    io_params: RobotIoParams | None = None,
    laser_url: str | None = None,
    windsonic_url: str | None = None,
    camera: CameraVision | None = None,
    clock: Callable[[], float] = time.monotonic,
    now_utc: Callable[[], dt.datetime] = lambda: dt.datetime.now(dt.UTC),
) -> CommissionReport:
    """Check the devices and read the window (module docstring); never enables torque."""
    params = io_params or RobotIoParams()
    report = CommissionReport(seconds=seconds)
    ports: list[DevicePort] = []

    def opened(url: str, name: str, **kwargs) -> DevicePort | None:
        try:
            port = open_port(url, **kwargs)
        except PortError as exc:
            report.devices.append(DeviceCheck(name, False, str(exc)))
            return None
        ports.append(port)
        return port

    camera_start_s = 0.0
    try:
        if camera is not None:
            camera_start_s = camera.clock()  # the camera's own clock: the wall's
            camera.start()
        opencr_port = opened(opencr_url, "opencr", device="OpenCR")
        if opencr_port is not None:
            report.devices.append(_check_opencr(opencr_port, params))
        board_port = opened(sensors_url, "sensor_board", baud=proto.BAUD, device="sensor board")
        board = None
        if board_port is not None:
            board = SensorBoardLink(board_port, clock)
            report.devices.append(_check_board(board, params))
        laser = windsonic = None
        if laser_url is not None:
            port = opened(laser_url, "laser", baud=LASER_BAUD, device="laser")
            if port is not None:
                laser = LaserLink(port, clock)
                try:
                    laser.wait_first_scan(params.safety.laser_start_timeout_s)
                except (LaserSilent, DeviceDisconnected) as exc:
                    report.devices.append(DeviceCheck("laser", False, str(exc)))
                    laser = None
        if windsonic_url is not None:
            ws = params.windsonic
            port = opened(
                windsonic_url, "windsonic", baud=ws.baud, framing=ws.framing, device="WindSonic"
            )
            if port is not None:
                windsonic = WindSonicLink(port, clock)
                try:
                    windsonic.wait_first_line(params.safety.windsonic_start_timeout_s)
                except (WindSonicSilent, DeviceDisconnected) as exc:
                    report.devices.append(DeviceCheck("windsonic", False, str(exc)))
                    windsonic = None
        board_ok = board is not None and report.device("sensor_board").ok
        if board_ok:
            _window(report, board, laser, windsonic, seconds, params, clock)
        else:
            report.mq3.refused = "no sensor board: the MQ-3 was not read"
        if camera is not None:
            report.devices.append(_camera_check(camera, camera.clock() - camera_start_s))
    finally:
        if camera is not None:
            camera.stop()
        for port in ports:
            port.close()
    order = ("opencr", "sensor_board", "laser", "windsonic", "camera")
    report.devices.sort(key=lambda d: order.index(d.name))
    report.time_utc = now_utc().isoformat(timespec="seconds")
    return report


def _check_opencr(port: DevicePort, params: RobotIoParams) -> DeviceCheck:
    p = params.opencr
    master = DxlMaster(port, p.reply_timeout_s, p.retries)
    try:
        model, firmware = master.ping(p.dxl_id)
    except (DxlTimeout, StatusError, DeviceDisconnected) as exc:
        return DeviceCheck("opencr", False, f"no answer to PING at id {p.dxl_id}: {exc}")
    if model != opencr.MODEL_NUMBER:
        return DeviceCheck(
            "opencr",
            False,
            f"id {p.dxl_id} answered model 0x{model:04X}; a Turtlebot3 OpenCR is "
            f"0x{opencr.MODEL_NUMBER:04X}",
        )
    return DeviceCheck(
        "opencr", True, f"Turtlebot3 OpenCR model 0x{model:04X}, firmware {firmware}"
    )


def _check_board(board: SensorBoardLink, params: RobotIoParams) -> DeviceCheck:
    try:
        hello = board.wait_hello(params.safety.hello_timeout_s)
    except (BoardSilent, proto.SchemaMismatchError, DeviceDisconnected) as exc:
        return DeviceCheck("sensor_board", False, str(exc))
    return DeviceCheck(
        "sensor_board",
        True,
        f"sketch version {hello.sketch_version}, protocol fingerprint "
        f"0x{hello.schema_fingerprint:08X} (this package's)",
    )


def _window(
    report: CommissionReport,
    board: SensorBoardLink,
    laser: LaserLink | None,
    windsonic: WindSonicLink | None,
    seconds: float,
    params: RobotIoParams,
    clock: Callable[[], float],
) -> None:
    """Read every sample of the window; the MQ-3's figures, the laser's and WindSonic's."""
    m = report.mq3
    times_s: list[float] = []
    adc: list[float] = []
    winds: list[float] = []
    wind_seq: int | None = None
    statuses: set[int] = set()
    scans_before = 0 if laser is None else laser.decoder.scans
    lines_before = 0 if windsonic is None else windsonic.reader.good_lines
    start_s = clock()
    end_s = start_s + seconds
    stale_s = params.safety.stale_sensor_s
    try:
        while clock() < end_s:
            got = board.next_sample(min(end_s, clock() + stale_s))
            for link in (laser, windsonic):
                if link is not None:
                    link.poll()
            if windsonic is not None:
                reading = windsonic.take()
                if reading is not None:
                    winds.append(reading.speed_mps)
                    statuses.add(reading.status)
            if got is None:
                continue
            sample, arrival_s = got
            times_s.append(arrival_s - start_s)
            adc.append(float(sample.mq3_adc))
            m.railed += bool(sample.status_bits & proto.STATUS_MQ3_RAIL)
            if windsonic is None and sample.wind_seq != wind_seq:
                wind_seq = sample.wind_seq
                wind = wind_from_sample(sample)
                if wind is not None:
                    winds.append(wind.speed_mps)
    except DeviceDisconnected as exc:
        m.refused = f"a device was lost during the window: {exc}"
    elapsed_s = max(clock() - start_s, 1e-9)
    if laser is not None:
        rate = (laser.decoder.scans - scans_before) / elapsed_s
        report.devices.append(DeviceCheck("laser", rate > 0, f"LDS-02 at {rate:.1f} revolutions/s"))
    if windsonic is not None:
        rate = (windsonic.reader.good_lines - lines_before) / elapsed_s
        bad = sorted(s for s in statuses if s != 0)
        status = "status 00 (OK)" if not bad else f"status codes {bad} (not OK)"
        report.devices.append(
            DeviceCheck("windsonic", rate > 0 and not bad, f"{rate:.2f} good lines/s, {status}")
        )
    m.samples = len(adc)
    m.wind_samples = len(winds)
    if winds:
        m.wind_mean_mps = sum(winds) / len(winds)
    drift_error = math.inf
    if m.samples >= 3:
        m.mean_adc, m.spread_adc, m.drift_adc_per_min, drift_error = mq3_statistics(times_s, adc)
    c = params.commissioning
    expected = int(seconds * SAMPLE_RATE_HZ)
    if m.refused:
        return
    if m.samples < max(3, c.min_sample_fraction * expected):
        m.refused = (
            f"{m.samples} MQ-3 samples in {seconds:g} s, fewer than "
            f"{c.min_sample_fraction:g} of the {expected} a 10 Hz board sends"
        )
    elif m.railed:
        m.refused = f"{m.railed} readings on a rail (0 or 1023): check the MQ-3's wiring and load"
    elif (
        abs(m.drift_adc_per_min) > c.max_drift_adc_per_min
        and abs(m.drift_adc_per_min) > c.min_drift_t * drift_error
    ):
        m.refused = (
            f"the MQ-3 is still warming (or the air is not clean): it drifted {m.drift_adc_per_min:+.2f} ADC counts/min "
            f"(+/- {drift_error:.2f}) over the window, more than [robot.commissioning] "
            f"max_drift_adc_per_min = {c.max_drift_adc_per_min:g}; leave it powered and "
            "commission again"
        )


def _camera_check(camera: CameraVision, seconds: float) -> DeviceCheck:
    """Frames per second over `seconds` of the camera's clock, and its detection passes."""
    counters = camera.counters()
    if counters["camera_error"]:
        return DeviceCheck("camera", False, str(counters["camera_error"]))
    frames = int(counters["camera_frames_captured"])
    passes = int(counters["camera_frames_detected"])
    if passes < 1:
        return DeviceCheck("camera", False, f"{frames} frames in {seconds:g} s, no detection pass")
    return DeviceCheck(
        "camera",
        True,
        f"{frames / seconds:.1f} frames/s, {passes} detection passes, "
        f"{counters['camera_detections']} boxes",
    )
