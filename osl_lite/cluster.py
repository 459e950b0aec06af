"""The cluster extra: a run's trials as Ray tasks, on a local Ray or on a cluster.

The only module that imports ray (`pip install 'osl-lite[cluster]'`), and only when a
`RayExecutor` is made. It is a `trials.TrialExecutor`: the same (index, seed, start) jobs
as the local worker pool, each run by `trials._checked_trial` in a task of one CPU, so a
trial's result is the one the local pool gives for it (a trial is deterministic).

- Connecting: `address` (HOST:PORT, ray://HOST:PORT or auto) is `ray.init(address=...)`;
  None starts a local Ray of this machine's cores and shuts it down at `close`. A Ray the
  caller has started already (`ray.init` in this process) is used as it is, and left up.
  Every node needs this package installed, at the driver's version.
- Jobs: at most IN_FLIGHT_PER_CPU x the cluster's CPUs are submitted at a time, so a run
  of 100,000 trials holds a few thousand task references, not 100,000.
- Step logs: a task writes its trial's log in a temporary folder on its own node and
  sends the bytes back with the result; the driver writes them into `logs_dir` under a
  temporary name and renames them, as the local pool's workers do. So `--logs` and the
  demonstrations work on a cluster whose nodes share no disk with the driver.
- Stopping: any exception in the driver (Ctrl-C, a failed trial) cancels every task
  still pending or running (`ray.cancel(force=True)`) before it propagates.
"""

from __future__ import annotations

import logging
import os
import socket
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from osl_lite import signals
from osl_lite.trials import TrialFailed, TrialResult, TrialSetup, _checked_trial, log_name

CLUSTER_EXTRA = "pip install 'osl-lite[cluster]'"
IN_FLIGHT_PER_CPU = 2  # tasks submitted per CPU: the next is queued while one runs
CONNECT_TIMEOUT_S = 5.0  # [s] for the head node to answer a TCP connection
ANSWER_TIMEOUT_S = 5.0  # [s] for it to answer as a gRPC (HTTP/2) server, as Ray's GCS does
# HTTP/2's client connection preface and an empty SETTINGS frame (RFC 9113 section 3.4)
_HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])
_HTTP2_SETTINGS = 4  # the frame type a gRPC server's preface starts with


class ClusterError(Exception):
    """Ray is missing or cannot be reached; the message says which and what to do."""


def _import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise ClusterError(f"Ray is not installed: {CLUSTER_EXTRA}") from None
    return ray


def _ray_trial(
    setup: tuple, job: tuple[int, int, int]
) -> tuple[int, TrialResult | None, str | None, bytes | None]:
    """One trial in a Ray task: (index, result, error line, the step log's bytes)."""
    scenario, method, config, keep_log, log_factory = setup
    index, seed, start = job
    try:
        if not keep_log:
            result = _checked_trial(scenario, method, config, seed, start, None, log_factory)
            return index, result, None, None
        with tempfile.TemporaryDirectory(prefix="osl-lite-trial-") as tmp:
            result = _checked_trial(scenario, method, config, seed, start, tmp, log_factory)
            return index, result, None, (Path(tmp) / log_name(seed, start)).read_bytes()
    except TrialFailed as exc:
        return index, None, str(exc), None


def _write_log(path: Path, data: bytes) -> None:
    """A step log received from a task, under a temporary name, then renamed whole."""
    partial = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        partial.write_bytes(data)
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)


def check_address(address: str) -> tuple[str, int] | None:
    """The (host, port) of a cluster address HOST:PORT or ray://HOST:PORT (None for auto:
    Ray finds it); ClusterError for anything else."""
    if address == "auto":
        return None
    host, colon, port = address.removeprefix("ray://").rpartition(":")
    if not (colon and host and port.isdigit() and 0 < int(port) < 65536):
        raise ClusterError(
            f"address {address!r}: expected HOST:PORT (the head node's, 6379 unless it was "
            f"started with another --port), ray://HOST:PORT (Ray Client) or auto"
        )
    return host.strip("[]"), int(port)


def _check_reachable(address: str) -> None:
    """A TCP connection to the address first: Ray itself retries one that nothing
    answers at for minutes, logging every try."""
    target = check_address(address)
    if target is None:
        return
    try:
        connection = socket.create_connection(target, timeout=CONNECT_TIMEOUT_S)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ClusterError(
            f"cannot connect to the Ray cluster at {address}: {reason} "
            f"(is `ray start --head` running there?)"
        ) from None
    with connection:
        _check_grpc(connection, address)


def _check_grpc(connection: socket.socket, address: str) -> None:
    """ClusterError unless the server answers HTTP/2's preface with its SETTINGS frame
    within ANSWER_TIMEOUT_S: Ray's GCS and Ray Client are gRPC servers, and ray.init waits
    on anything else (a port that accepts and never answers) without end."""
    connection.settimeout(ANSWER_TIMEOUT_S)
    try:
        connection.sendall(_HTTP2_PREFACE)
        header = b""
        while len(header) < 9:
            chunk = connection.recv(9 - len(header))
            if not chunk:
                break
            header += chunk
    except TimeoutError:
        raise ClusterError(
            f"the server at {address} accepted a connection but did not answer as a Ray "
            f"cluster's GCS (gRPC) within {ANSWER_TIMEOUT_S:g} s: is it Ray's port?"
        ) from None
    except OSError as exc:
        raise ClusterError(f"cannot talk to the server at {address}: {exc.strerror}") from None
    if len(header) < 9 or header[3] != _HTTP2_SETTINGS:
        raise ClusterError(
            f"the server at {address} is not a Ray cluster's GCS: it does not speak gRPC "
            f"(answered {header[:16]!r})"
        )


class RayExecutor:
    """Trials as Ray tasks (`trials.TrialExecutor`); see the module's docstring."""

    def __init__(self, address: str | None = None) -> None:
        if address is not None:
            check_address(address)
        self._ray = _import_ray()
        self.address = address
        self._started = False  # this executor called ray.init: close() calls ray.shutdown
        self._remote: Any = None

    def connect(self) -> None:
        """Join the cluster at `address`, or start a local Ray; ClusterError if neither."""
        ray = self._ray
        if not ray.is_initialized():
            options: dict[str, Any] = {"logging_level": logging.WARNING}
            if self.address is None:  # the settings of a Ray this process starts
                options |= {"address": "local", "include_dashboard": False}
            else:
                _check_reachable(self.address)
                options["address"] = self.address
            previous = signals.handlers()  # ray.init sets its own SIGTERM handler
            try:
                ray.init(**options)
            except Exception as exc:  # Ray raises ConnectionError, ValueError, RuntimeError...
                reason = " ".join(str(exc).split()) or type(exc).__name__
                where = (
                    "start a local Ray"
                    if self.address is None
                    else f"connect to the Ray cluster at {self.address}"
                )
                raise ClusterError(f"cannot {where}: {reason}") from None
            finally:
                signals.restore(previous)  # SIGTERM ends the command with 143, as before
            self._started = True
        if self._remote is None:
            self._remote = ray.remote(num_cpus=1)(_ray_trial)

    def run(
        self, setup: TrialSetup, jobs: Iterator[tuple[int, int, int]], trials: int
    ) -> Iterator[tuple[int, TrialResult]]:
        ray = self._ray
        self.connect()
        cpus = int(ray.cluster_resources().get("CPU", 1))
        limit = min(trials, IN_FLIGHT_PER_CPU * max(cpus, 1))
        scenario, method, config, logs_dir, log_factory = setup
        shared = ray.put((scenario, method, config, logs_dir is not None, log_factory))
        pending: dict[Any, tuple[int, int, int]] = {}
        try:
            while True:
                while len(pending) < limit and (job := next(jobs, None)) is not None:
                    pending[self._remote.remote(shared, job)] = job
                if not pending:
                    return
                refs = list(pending)
                while not ray.wait(refs, num_returns=1, timeout=0.25)[0]:  # one is done
                    signals.raise_pending()  # a signal whose first raise was dropped
                # then take all that are
                ready, _ = ray.wait(refs, num_returns=len(refs), timeout=0)
                for ref in ready:
                    job = pending.pop(ref)
                    try:
                        index, result, error, log = ray.get(ref)
                    except ray.exceptions.RayError as exc:  # a node or worker lost
                        raise TrialFailed(
                            f"trial seed {job[1]} start {job[2]} failed on Ray: "
                            f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}"
                        ) from None
                    if error is not None:
                        raise TrialFailed(error)
                    if log is not None:
                        _write_log(Path(logs_dir) / log_name(job[1], job[2]), log)
                    yield index, result
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise

    def close(self) -> None:
        """ray.shutdown if this executor called ray.init: a local Ray stops, a cluster is
        only disconnected from."""
        if self._started:
            self._ray.shutdown()
            self._started = False
            self._remote = None
