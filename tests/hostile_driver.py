"""Runs a batch of CLI cases in this one process, for tests/test_hostile_harness.py.

    python tests/hostile_driver.py CASES.json   ->  one JSON line per case on stdout

Each case is {"argv": [...], "env": {...}}: `osl_lite.cli.main(argv)` is called with the
environment variables set, its stdout discarded and its stderr kept, under a per-case
alarm of CASE_TIMEOUT_S (a hang is reported, not waited for). The process runs under
the RLIMIT_AS the test sets. A line says the exit status, whether a traceback escaped
main or was printed ("Traceback", "Exception ignored"), whether it timed out, and the
peak resident memory so far [MiB].
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import os
import resource
import signal
import sys
import time
import traceback

CASE_TIMEOUT_S = 20


class CaseTimeout(BaseException):
    """The case ran past CASE_TIMEOUT_S (a BaseException: no handler of main catches it)."""


def _expire(signum, frame):
    raise CaseTimeout


def run_case(case: dict) -> dict:
    from osl_lite.cli import main

    saved = {key: os.environ.get(key) for key in case.get("env", {})}
    os.environ.update(case.get("env", {}))
    for handler in list(logging.root.handlers):  # basicConfig binds the stderr of now
        logging.root.removeHandler(handler)
    err = io.StringIO()
    status, escaped, timed_out = None, "", False
    began = time.monotonic()
    signal.signal(signal.SIGALRM, _expire)
    signal.alarm(CASE_TIMEOUT_S)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            status = main(case["argv"])
    except CaseTimeout:
        timed_out = True
    except BaseException:  # anything main let out is a traceback the user would see
        escaped = traceback.format_exc(limit=-3)
    finally:
        signal.alarm(0)
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
    text = err.getvalue()
    return {
        "status": status,
        "traceback": bool(escaped) or "Traceback" in text or "Exception ignored" in text,
        "detail": (escaped or text)[-600:],
        "timed_out": timed_out,
        "seconds": round(time.monotonic() - began, 2),
        "peak_rss_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
    }


def main() -> None:
    with open(sys.argv[1], encoding="utf-8") as handle:
        cases = json.load(handle)
    for index, case in enumerate(cases):
        result = run_case(case)
        print(json.dumps({"index": index, **result}), flush=True)


if __name__ == "__main__":
    main()
