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

import logging  # noqa: F401  (its at-fork hooks are registered before ours)
import os
import signal
import sys
import threading
from types import FrameType

EXIT_INTERRUPTED = 128 + signal.SIGINT  # 130
EXIT_TERMINATED = 128 + signal.SIGTERM  # 143

_received: list[int] = []  # the signals that ended the command, first first
_delivered = [False]  # the interrupt reached the command's own handling (`delivered()`)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the main thread is, as Ctrl-C raises KeyboardInterrupt."""


_forking = [False]  # a worker process is being forked: a raise now would be dropped


def _fork_begins() -> None:
    _forking[0] = True


def _fork_ends() -> None:
    _forking[0] = False


# before: called in reverse order of registration, so ours runs before the hooks of the
# modules imported earlier (logging's); after: in order, so ours runs after theirs
os.register_at_fork(before=_fork_begins, after_in_parent=_fork_ends, after_in_child=_fork_ends)


def _on_sigterm(signum: int, _frame: FrameType | None) -> None:
    _received.append(signum)
    if not _forking[0]:  # else raise_pending() raises it once the fork is done
        raise Terminated(f"{signal.Signals(signum).name} received")


def _on_sigint(signum: int, _frame: FrameType | None) -> None:
    _received.append(signum)
    if not _forking[0]:
        raise KeyboardInterrupt


def raise_pending() -> None:
    """Raise the interrupt again if a signal came and its first raise was dropped.

    A handler's exception lands wherever the main thread is, and Python drops one raised
    inside a callback it calls itself (an at-fork hook of the logging module while a
    worker process starts: "Exception ignored in ..."). So the handlers do not raise
    while a fork is under way, and the work loops (the trial executors' waits, the
    progress callbacks) call this; once the command's own handling has the interrupt
    (`delivered()`), it does nothing."""
    if _received and not _delivered[0]:
        if _received[0] == signal.SIGTERM:
            raise Terminated("SIGTERM received")
        raise KeyboardInterrupt


def delivered() -> None:
    """The command is handling the interrupt: `raise_pending` raises no more.

    The interrupt can land inside one of multiprocessing's finalizers (a worker pipe's or
    process's, run by the garbage collector); the exit then runs that finalizer a second
    time, and it fails on the attributes its first, cut run removed. Its work was done:
    from here on such a failure is not reported (every other unraisable error still is)."""
    _delivered[0] = True
    previous = sys.unraisablehook

    def quiet_finalizers(unraisable) -> None:
        if type(unraisable.object).__name__ == "Finalize" and isinstance(
            unraisable.exc_value, AttributeError
        ):
            return
        previous(unraisable)

    if getattr(sys.unraisablehook, "__name__", "") != "quiet_finalizers":
        sys.unraisablehook = quiet_finalizers


def install() -> None:
    """This module's handlers for SIGINT and SIGTERM (from the main thread only)."""
    _received.clear()
    _delivered[0] = False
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
    _delivered[0] = False
    if exit_code == EXIT_TERMINATED:
        raise Terminated("SIGTERM received")
    raise KeyboardInterrupt
