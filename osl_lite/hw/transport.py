"""The serial port: the only module that imports pyserial.

`open_port(url)` accepts whatever `serial.serial_for_url` does: a device path
(/dev/ttyACM0, a pseudo-terminal from `osl-lite emulate`), loop://, socket://host:port,
spy://PATH?file=... Everything above it sees only the `BytePort` methods.

A port that fails once open (the USB cable pulled, the emulator killed: pyserial's
SerialException, an OSError such as EIO, termios.error from a flush) raises `DeviceDisconnected`, one line naming
the device and its port: "OpenCR on /dev/ttyACM0 disconnected (read failed: ...)". A
write that times out is not a disconnection and stays pyserial's SerialTimeoutException.
"""

from __future__ import annotations

import termios
from collections.abc import Callable
from typing import Protocol, TypeVar

import serial

T = TypeVar("T")

OPENCR_BAUD = 1_000_000  # [bit/s] the node's setting; ignored over USB CDC
READ_TIMEOUT_S = 0.002  # [s] one read() waits at most this long for the first byte


def read_came_empty(clock: Callable[[], float]) -> None:
    """Say that a read waited its whole timeout and got no byte: the host is waiting on a
    device. The emulator's SimulatedClock moves on only then when nothing was answered
    (osl_lite/emulator/clock.py); a wall clock (time.monotonic) has no such method, and
    this does nothing."""
    waited = getattr(clock, "host_waited", None)
    if waited is not None:
        waited()


class BytePort(Protocol):
    """What the link code needs from a port (pyserial's Serial has all of it)."""

    @property
    def in_waiting(self) -> int: ...

    def read(self, size: int = 1) -> bytes: ...

    def write(self, data: bytes) -> int | None: ...

    def reset_input_buffer(self) -> None: ...

    def close(self) -> None: ...


class PortError(OSError):
    """A port that cannot be opened; the message names it and says why."""


class DeviceDisconnected(OSError):
    """An open port failed: the device is gone. The message names the device and port."""


class DevicePort:
    """A pyserial port that names its device when it fails (see the module docstring)."""

    def __init__(self, port: serial.SerialBase, device: str, url: str) -> None:
        self._port = port
        self.device = device
        self.url = url

    def _call(self, operation: Callable[[], T]) -> T:
        try:
            return operation()
        except serial.SerialTimeoutException:
            raise
        except OSError as exc:  # SerialException is an OSError too
            raise DeviceDisconnected(f"{self.device} on {self.url} disconnected ({exc})") from None
        except termios.error as exc:  # tcflush on a hung-up tty; not an OSError
            detail = OSError(*exc.args)
            raise DeviceDisconnected(
                f"{self.device} on {self.url} disconnected ({detail})"
            ) from None

    @property
    def in_waiting(self) -> int:
        return self._call(lambda: self._port.in_waiting)

    def read(self, size: int = 1) -> bytes:
        return self._call(lambda: self._port.read(size))

    def write(self, data: bytes) -> int | None:
        return self._call(lambda: self._port.write(data))

    def reset_input_buffer(self) -> None:
        self._call(self._port.reset_input_buffer)

    def close(self) -> None:
        try:
            self._port.close()
        except OSError:
            pass  # closing a port whose device is gone: nothing left to release


def open_port(
    url: str,
    baud: int = OPENCR_BAUD,
    read_timeout_s: float = READ_TIMEOUT_S,
    framing: str = "8N1",
    device: str = "serial device",
) -> DevicePort:
    """Open `url` raw, with a short read timeout; PortError with the reason.

    `framing` is data bits, parity (N, E, O) and stop bits, as "8N1" (the default);
    `device` names it in a DeviceDisconnected ("OpenCR", "sensor board").
    """
    try:
        bytesize, parity, stopbits = int(framing[0]), framing[1], int(framing[2:])
        port = serial.serial_for_url(
            url,
            baudrate=baud,
            timeout=read_timeout_s,
            write_timeout=1.0,
            bytesize=bytesize,
            parity=parity,
            stopbits=stopbits,
        )
    except (serial.SerialException, ValueError, IndexError) as exc:
        raise PortError(f"cannot open serial port {url!r}: {exc}") from None
    return DevicePort(port, device, url)
