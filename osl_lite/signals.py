"""How a long command ends on SIGINT and SIGTERM: at once, with 130 or 143, nothing partial.

`osl-lite` turns SIGTERM into `Terminated`, a KeyboardInterrupt, so every command's
Ctrl-C path (stop the work, write nothing partial, one line saying what was done) is
also its SIGTERM path; `exit_status()` is then 128 + the signal: 130 for SIGINT, 143 for
SIGTERM, as a shell reports them.

The robot's run (osl_lite/hw/safety.py SignalGuard) takes both signals itself, to stop
the motors first, and ignores them afterwards. Code that runs a robot search inside
another command (the bench's serial group) calls `resume_after_stop(exit_code)`: a
search that a signal stopped puts this module's handlers back and raises here, so the
command ends as well instead of going on.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType

EXIT_INTERRUPTED = 128 + signal.SIGINT  # 130
EXIT_TERMINATED = 128 + signal.SIGTERM  # 143

_received: list[int] = []  # the signals that ended the command, first first


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the main thread is, as Ctrl-C raises KeyboardInterrupt."""


def _on_sigterm(signum: int, _frame: FrameType | None) -> None:
    _received.append(signum)
    raise Terminated(f"{signal.Signals(signum).name} received")


def _on_sigint(signum: int, _frame: FrameType | None) -> None:
    _received.append(signum)
    raise KeyboardInterrupt


def install() -> None:
    """This module's handlers for SIGINT and SIGTERM (from the main thread only)."""
    _received.clear()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)
        signal.signal(signal.SIGINT, _on_sigint)


def restore(previous: dict[int, object]) -> None:
    """The handlers `handlers()` saved, back (main thread only); a signal set to be
    ignored meanwhile stays ignored (the robot's run, once a signal stopped it)."""
    if threading.current_thread() is threading.main_thread():
        for signum, handler in previous.items():
            if signal.getsignal(signum) is not signal.SIG_IGN:
                signal.signal(signum, handler)  # type: ignore[arg-type]


def handlers() -> dict[int, object]:
    """The current SIGINT and SIGTERM handlers, to put back with `restore`."""
    return {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM)}


def exit_status() -> int:
    """128 + the first signal that ended the command; 130 for a KeyboardInterrupt raised
    without one (a test, a library)."""
    return 128 + _received[0] if _received else EXIT_INTERRUPTED


def resume_after_stop(exit_code: int) -> None:
    """After a robot search that returned `exit_code`: when a signal stopped it (130 /
    143), this module's handlers come back and the interrupt is raised here."""
    if exit_code not in (EXIT_INTERRUPTED, EXIT_TERMINATED):
        return
    install()
    _received.append(exit_code - 128)
    if exit_code == EXIT_TERMINATED:
        raise Terminated("SIGTERM received")
    raise KeyboardInterrupt
