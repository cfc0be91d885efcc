"""The ``jaxga`` command (docs/cli.md): a parser per command, no logic of its own.

Every command calls the library. Errors are printed as one line starting ``error:`` with exit
code 2; a plan that may not be flown is printed all the same, with a ``warning:`` line on
stderr and exit code 3.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from .. import __version__
from .._devices import enable_compilation_cache
from ..errors import JaxgaError
from ..scenario_io import shipped_scenarios
from . import compare, evaluate, export, generate, info, paper, replan, solve, sweep
from .options import EXIT_ERROR, Parser
from .outputs import checkpoints

COMMANDS = (info, evaluate, solve, sweep, compare, paper, replan, generate, export)  # --help's order
EXIT_INTERRUPTED = 130


def build_parser() -> argparse.ArgumentParser:
    """The parser of the ``jaxga`` command: each command module adds its own."""
    parser = Parser(
        prog="jaxga",
        description=(
            "Plan UAV safety-inspection routes in a factory: fuzzy time windows, 3D A* "
            "distances around obstacles, and a hybrid genetic algorithm run as one batched "
            "JAX program."
        ),
        epilog=f"Shipped scenarios: {', '.join(shipped_scenarios())}. A scenario is named by "
               "path or shipped name.",
    )
    parser.add_argument("--version", action="version", version=f"jaxga {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for command in COMMANDS:
        command.add(sub)
    return parser


def _interrupted(args) -> str:
    """The line of an interrupted command, saying where its work is kept."""
    out = getattr(args, "out", None)
    kept = (f"; the work done so far is kept in {out}: run the same command with --resume "
            "to go on") if hasattr(args, "resume") and out and checkpoints(out) else ""
    return f"\nerror: interrupted{kept}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``jaxga`` command; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_ERROR
    enable_compilation_cache()
    try:
        return args.run(args)
    except JaxgaError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except BrokenPipeError:  # the reader went away (e.g. `| head`): not an error of ours
        sys.stdout = open(os.devnull, "w")
        return 0
    except KeyboardInterrupt:
        print(_interrupted(args), file=sys.stderr)
        return EXIT_INTERRUPTED
