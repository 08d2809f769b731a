"""The ``tsrrlca`` command line: one sub-command per job, each defined in its own module.

Every module listed in :data:`COMMAND_MODULES` exposes ``register(subparsers)``, which adds its
sub-command(s) and sets ``func`` on the parser to a function ``(args) -> int`` (the exit code).
Modules are imported only when the command line is parsed, and a :class:`TsrrlcaError` becomes a
one-line message on standard error and exit code 1. What the command modules share (argument
types, the options several commands take) is in :mod:`tsrrlca.arguments`, never here: this
module imports the command modules, not the other way round.

Building the parser imports every command module, so ``tsrrlca --help`` costs what their
module-level imports cost: a command module imports plotting, vision, physics, learning and
Prolog (matplotlib, cv2, pymunk, sklearn, janus) inside the function that runs its command.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from tsrrlca import __version__
from tsrrlca.errors import TsrrlcaError
from tsrrlca.limits import clipped, shown

#: Longest error message the command line prints (characters).
MESSAGE_CHARACTERS = 2_000

#: Modules that define sub-commands, in the order ``tsrrlca --help`` lists them.
COMMAND_MODULES = (
    "tsrrlca.sim.commands",
    "tsrrlca.perception.commands",
    "tsrrlca.relational.commands",
    "tsrrlca.traces.commands",
    "tsrrlca.traces.real_log_commands",
    "tsrrlca.learning.commands",
    "tsrrlca.learning.learn_commands",
    "tsrrlca.learning.evaluate_commands",
    "tsrrlca.control.run_commands",
    "tsrrlca.demo",
    "tsrrlca.experiments.commands",
    "tsrrlca.experiments.report",
)


# ------------------------------------------------------------------ the command line


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tsrrlca",
        description="Relational reinforcement learning with continuous actions for a mobile robot.",
    )
    parser.add_argument("--version", action="version", version=f"tsrrlca {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv``; the exit code. No traceback reaches the user: a
    :class:`TsrrlcaError` is its one-line message (exit 1), anything else a one-line
    internal error naming the exception (exit 2)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    for number, arg in enumerate(argv, start=1):
        try:
            arg.encode("utf-8")
        except UnicodeEncodeError:
            print(
                f"tsrrlca: argument {number} ({shown(arg)}): not valid UTF-8; file names "
                "given to tsrrlca must be UTF-8 (the trace DB and Prolog hold them as text)",
                file=sys.stderr,
            )
            return 2
    args = build_parser().parse_args(argv)
    args.argv = ["tsrrlca", *argv]  # the command line, for the records a command writes
    try:
        return int(args.func(args) or 0)
    except TsrrlcaError as exc:
        print(f"tsrrlca {args.command}: {clipped(str(exc), MESSAGE_CHARACTERS)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"tsrrlca {args.command}: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print(f"tsrrlca {args.command}: out of memory", file=sys.stderr)
        return 2
    except RecursionError:
        print(f"tsrrlca {args.command}: internal error: nesting too deep", file=sys.stderr)
        return 2
    except Exception as exc:  # the last line of defence: a bug, reported in one line
        print(
            f"tsrrlca {args.command}: internal error: {type(exc).__name__}: "
            f"{clipped(str(exc), 300)} (a bug in tsrrlca; please report it)",
            file=sys.stderr,
        )
        return 2


if __name__ == "__main__":
    sys.exit(main())
