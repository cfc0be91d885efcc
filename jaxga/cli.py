"""The ``jaxga`` command: argument parsing, terminal tables and ``--json`` documents (SPEC 9).

It holds no logic of its own: every command calls the library. Errors are printed as one line
starting ``error:`` with exit code 2; a plan that may not be flown is printed all the same,
with a ``warning:`` line on stderr and exit code 3.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from . import __version__
from .astar import flight_map
from .errors import JaxgaError, ParameterError
from .evaluate import evaluate
from .params import OVERRIDE_NAMES, params_from_scenario, with_overrides
from .plan import Plan, parse_routes
from .report import distance_table, plan_report, scenario_summary
from .scenario import POLICIES, load_scenario, shipped_scenarios

EXIT_ERROR = 2
EXIT_INFEASIBLE = 3


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one ``error:`` line and exit code 2."""

    def error(self, message: str):  # noqa: D401 - argparse's name
        self.exit(EXIT_ERROR, f"error: {message} (see '{self.prog} --help')\n")


def _parse_set(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep:
        raise ParameterError(f"--set {text!r}: expected NAME=VALUE, e.g. speed=1.5")
    try:
        return name.strip(), float(value)
    except ValueError:
        raise ParameterError(f"--set {text!r}: value {value!r} is not a number") from None


def build_parser() -> argparse.ArgumentParser:
    """The parser of the ``jaxga`` command and its subcommands."""
    scenarios = ", ".join(shipped_scenarios())
    parser = _Parser(
        prog="jaxga",
        description=(
            "Plan UAV safety-inspection routes in a factory: fuzzy time windows, 3D A* "
            "distances around obstacles, and a hybrid genetic algorithm run as one batched "
            "JAX program."
        ),
        epilog=f"Shipped scenarios: {scenarios}. A scenario is named by path or shipped name.",
    )
    parser.add_argument("--version", action="version", version=f"jaxga {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    common = _Parser(add_help=False)
    common.add_argument("scenario", metavar="SCENARIO",
                        help=f"a scenario TOML file, or a shipped name ({scenarios})")
    common.add_argument("--json", action="store_true",
                        help="print one JSON document on stdout instead of tables")
    common.add_argument("--no-cache", action="store_true",
                        help="recompute the A* distances instead of reading the on-disk cache")

    info = sub.add_parser(
        "info", parents=[common], help="show a scenario and its A* distance matrix",
        description="Show the scenario's map, fleet, costs and points, and the A* distance "
                    "matrix between the depot and the points (metres).",
    )
    info.set_defaults(run=_info)

    ev = sub.add_parser(
        "evaluate", parents=[common], help="evaluate a route set with the reference evaluator",
        description="Schedule and cost a given route set with the NumPy reference evaluator: "
                    "per-UAV distance, times and battery, each inspection's start and "
                    "penalty, the cost split and every violated constraint.",
        epilog='Example: jaxga evaluate factory20-open --routes "0-2-16-6-3-4-13-0;'
               '0-14-5-11-19-7-18-8-10-17-0;0-15-12-9-20-1-0"',
    )
    ev.add_argument("--routes", required=True, metavar="ROUTES",
                    help='routes by point id, ";" between UAVs, e.g. "0-2-16-0;0-14-5-0"')
    ev.add_argument("--policy", choices=POLICIES,
                    help="timing policy (default: the scenario's)")
    ev.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", type=str,
                    help=f"override a parameter; names: {', '.join(OVERRIDE_NAMES)}")
    ev.set_defaults(run=_evaluate)
    return parser


def _info(args) -> int:
    scenario = load_scenario(args.scenario)
    fm = flight_map(scenario, use_cache=not args.no_cache)
    if args.json:
        doc = {**scenario.to_document(), "ids": scenario.node_ids.tolist(),
               "distances": fm.distances.tolist()}
        print(json.dumps(doc))
    else:
        print(scenario_summary(scenario))
        print()
        print(distance_table(scenario.node_ids, fm.distances))
    return 0


def _evaluate(args) -> int:
    scenario = load_scenario(args.scenario)
    overrides = dict(_parse_set(s) for s in args.set)
    params = with_overrides(params_from_scenario(scenario), overrides)
    routes = parse_routes(args.routes)
    fm = flight_map(scenario, use_cache=not args.no_cache)
    plan = evaluate(scenario, routes, params=params, policy=args.policy, flight_map=fm)
    return _print_plan(plan, args.json)


def _print_plan(plan: Plan, as_json: bool) -> int:
    if not plan.feasible:
        print(f"warning: the plan is infeasible: {len(plan.violations)} violation(s): "
              + "; ".join(v.describe() for v in plan.violations), file=sys.stderr)
    if as_json:
        print(json.dumps(plan.to_dict()))
    else:
        if not plan.feasible:
            print(f"warning: INFEASIBLE plan, {len(plan.violations)} violation(s)")
        print(plan_report(plan))
    return 0 if plan.feasible else EXIT_INFEASIBLE


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``jaxga`` command; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_ERROR
    try:
        return args.run(args)
    except JaxgaError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
