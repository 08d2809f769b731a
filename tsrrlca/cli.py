"""The ``tsrrlca`` command line: one sub-command per job, each defined in its own module.

Every module listed in :data:`COMMAND_MODULES` exposes ``register(subparsers)``, which adds its
sub-command(s) and sets ``func`` on the parser to a function ``(args) -> int`` (the exit code).
Modules are imported only when the command line is parsed, and a :class:`TsrrlcaError` becomes a
one-line message on standard error and exit code 1.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from tsrrlca import __version__
from tsrrlca.errors import TsrrlcaError

#: Modules that define sub-commands, in the order ``tsrrlca --help`` lists them.
COMMAND_MODULES = (
    "tsrrlca.sim.commands",
    "tsrrlca.perception.commands",
    "tsrrlca.relational.commands",
    "tsrrlca.traces.commands",
    "tsrrlca.learning.commands",
    "tsrrlca.learning.learn_commands",
    "tsrrlca.control.run_commands",
    "tsrrlca.demo",
    "tsrrlca.experiments.commands",
    "tsrrlca.experiments.report",
)


def positive_int(text: str) -> int:
    """An argparse type: a whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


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
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    args.argv = ["tsrrlca", *argv]  # the command line, for the records a command writes
    try:
        return int(args.func(args) or 0)
    except TsrrlcaError as exc:
        print(f"tsrrlca {args.command}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"tsrrlca {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
