"""osl-lite: odour source localization for a Turtlebot3, with its own simulator.

A wrong name, option, config file or destination ends with one line on stderr that says
what is valid, and exit status 2; never a traceback. Results are checked writable before
the work starts, and written whole (osl_lite/outputs.py). Long commands draw a progress
line on stderr when it is a terminal (`--quiet` turns it off). Ctrl-C stops at once with
exit status 130, SIGTERM with 143 (osl_lite/signals.py), writing nothing partial.

The commands come in three groups, each with its options and handlers: the robot's
(robot.py), the simulator's (simulator.py) and the lab's (lab.py); this module puts their
parsers together and turns every error into its one line and exit status.
"""

from __future__ import annotations

import argparse
import sys

from osl_lite import signals
from osl_lite.cli import lab, robot, simulator
from osl_lite.cli.common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_USAGE,
    Interrupted,
    Parser,
    UsageError,
)

__all__ = [
    "COMMANDS",
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_USAGE",
    "Interrupted",
    "UsageError",
    "build_parser",
    "main",
]

DESCRIPTION = """\
Odour source localization for a Turtlebot3 (vision and olfaction fusion, and the
moth-inspired and Bayesian experts), with its own simulator. Search in simulation,
reproduce a paper's table, or drive the robot over its serial ports."""

# every group's commands, in the order `osl-lite --help` lists them
_GROUPS = {**robot.COMMANDS, **simulator.COMMANDS, **lab.COMMANDS}
ORDER = (
    "sim",
    "trials",
    "experiment",
    "sweep",
    "scenarios",
    "methods",
    "lab-compare",
    "bench",
    "plume-stats",
    "emulate",
    "run",
    "replay",
    "demos",
    "commission",
    "site",
    "stop-motors",
)
COMMANDS = {name: _GROUPS[name].run for name in ORDER}


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Each command's help on its name's row: argparse measures the command names without
    the indent they are printed with, and wraps the longest onto a row of their own."""

    def add_argument(self, action: argparse.Action) -> None:
        super().add_argument(action)
        if isinstance(action, argparse._SubParsersAction):
            indent = self._current_indent + 2 * self._indent_increment
            longest = max(len(name) for name in action.choices)
            self._action_max_length = max(self._action_max_length, indent + longest)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="osl-lite",
        description=DESCRIPTION,
        formatter_class=_HelpFormatter,
        epilog="`osl-lite COMMAND --help` gives a command's options.",
    )
    sub = parser.add_subparsers(
        dest="command", required=True, parser_class=Parser, title="commands", metavar="COMMAND"
    )
    for name in ORDER:
        command = _GROUPS[name]
        p = sub.add_parser(name, help=command.help, description=f"osl-lite {name}: {command.help}.")
        if command.add_options is not None:
            command.add_options(p)
    return parser


def _one_line(exc: Exception) -> str:
    """The message on one line, whatever text it quotes (a file name, a library's reason)."""
    return " ".join(str(exc).splitlines())


def _loaded_errors(names: tuple[tuple[str, str], ...]) -> tuple[type[Exception], ...]:
    """The exception classes (module, class) of the modules this command loaded: one of a
    module never imported cannot have been raised, and importing it only to catch it
    would load the simulator into the robot's commands (tests/test_imports.py)."""
    return tuple(
        getattr(sys.modules[module], name) for module, name in names if module in sys.modules
    )


# Raised by the simulator side only: caught when their modules were loaded.
USAGE_ERRORS_OF = (("osl_lite.cluster", "ClusterError"),)
FAILURES_OF = (("osl_lite.trials", "TrialFailed"),)


def main(argv: list[str] | None = None) -> int:
    from osl_lite.inputs import InputError
    from osl_lite.outputs import OutputError
    from osl_lite.params import ConfigError
    from osl_lite.policy.contract import ContractError

    previous = signals.handlers()
    signals.install()  # SIGTERM ends a command as Ctrl-C does, with 143
    try:
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as exc:  # --help printed its text
            return exc.code if isinstance(exc.code, int) else EXIT_USAGE
        return COMMANDS[args.command](args)
    except (UsageError, ConfigError, OutputError, ContractError, InputError) as exc:
        print(f"osl-lite: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except Interrupted as exc:
        signals.delivered()
        print(f"osl-lite: {exc}", file=sys.stderr)
        return signals.exit_status()
    except KeyboardInterrupt:
        signals.delivered()
        print("osl-lite: interrupted", file=sys.stderr)
        return signals.exit_status()
    except BrokenPipeError:  # output piped into `head` and closed: not an error of ours
        sys.stderr.close()
        return 0
    except Exception as exc:
        if isinstance(exc, _loaded_errors(USAGE_ERRORS_OF)):
            print(f"osl-lite: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_USAGE
        if isinstance(exc, _loaded_errors(FAILURES_OF)):
            print(f"osl-lite: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_FAILED
        raise
    finally:
        signals.restore(previous)
