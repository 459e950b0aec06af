"""DYNAMIXEL Protocol 2.0 transactions over a port: ping, read, write, with a reply
timeout and a bounded retry.

One transaction: drop stale input, send the instruction packet, feed whatever arrives
to a `PacketDecoder` until the status packet from that id comes or `reply_timeout_s`
passes; on a timeout send it again, at most `retries` more times, then raise
`DxlTimeout`. Every instruction used here (READ, and WRITEs of absolute values) can be
repeated safely. A status packet with an error raises `StatusError` without retrying:
the device heard the request and refused it.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from osl_lite.hw.opencr import dynamixel as dxl
from osl_lite.hw.opencr.dynamixel import Packet, PacketDecoder
from osl_lite.hw.transport import BytePort, read_came_empty


class DxlTimeout(TimeoutError):
    """No status packet came back in time, after every retry."""


class DxlMaster:
    """The master end of a Protocol 2.0 link. Counters: transactions, timeouts, retries."""

    def __init__(
        self,
        port: BytePort,
        reply_timeout_s: float = 0.05,
        retries: int = 2,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.port = port
        self.reply_timeout_s = reply_timeout_s
        self.retries = retries
        self.clock = clock
        self.decoder = PacketDecoder()
        self.transactions = 0
        self.timeouts = 0
        self.retried = 0

    def transact(self, packet: bytes, dxl_id: int) -> Packet:
        """Send `packet` and return the status packet from `dxl_id`."""
        self.transactions += 1
        for attempt in range(self.retries + 1):
            if attempt:
                self.retried += 1
            self.port.reset_input_buffer()
            self.decoder.reset()
            self.port.write(packet)
            deadline = self.clock() + self.reply_timeout_s
            while True:
                # the time before the read: a reply that came while it waited is taken,
                # even when the clock passed the deadline meanwhile (simulated time moves
                # on as soon as the emulated OpenCR has answered a velocity write)
                began_s = self.clock()
                data = self.port.read(max(1, self.port.in_waiting))
                if not data:
                    read_came_empty(self.clock)
                for reply in self.decoder.feed(data):
                    if reply.is_status and reply.id == dxl_id:
                        return reply
                if began_s >= deadline:
                    break
            self.timeouts += 1
        raise DxlTimeout(
            f"no status packet from id {dxl_id} within {self.reply_timeout_s * 1000:.0f} ms, "
            f"{self.retries + 1} tries"
        )

    def ping(self, dxl_id: int) -> tuple[int, int]:
        """(model number, firmware version)."""
        return dxl.parse_ping_status(self.transact(dxl.ping_packet(dxl_id), dxl_id), dxl_id)

    def read(self, dxl_id: int, address: int, length_bytes: int) -> bytes:
        reply = self.transact(dxl.read_packet(dxl_id, address, length_bytes), dxl_id)
        return dxl.check_status(reply, dxl_id, length_bytes)

    def write(self, dxl_id: int, address: int, data: bytes) -> None:
        reply = self.transact(dxl.write_packet(dxl_id, address, data), dxl_id)
        dxl.check_status(reply, dxl_id, 0)

    def send(self, packet: bytes, dxl_id: int) -> bytes:
        """Any prepared instruction packet (opencr's builders); the status params."""
        return dxl.check_status(self.transact(packet, dxl_id), dxl_id)
