"""`--foxglove [HOST:]PORT`: where the live server listens (loopback unless a host is named)."""

from __future__ import annotations

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765


def parse_address(text: str) -> tuple[str, int]:
    """'8765' -> (127.0.0.1, 8765); 'HOST:PORT' -> (HOST, PORT). ValueError saying what
    is valid. Port 0 lets the system choose (the server reports it)."""
    expected = f"expected [HOST:]PORT, a port in 0..65535 (default {DEFAULT_HOST}:{DEFAULT_PORT})"
    host, _, port_text = text.rpartition(":")
    host = host.strip("[]") if host else DEFAULT_HOST
    if not host or not port_text.isdigit() or int(port_text) > 65535:
        raise ValueError(f"{expected}, got {text!r}")
    return host, int(port_text)
