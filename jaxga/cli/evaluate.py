"""``jaxga evaluate``: a given route set scheduled and costed by the reference evaluator."""

from __future__ import annotations

import json
import sys

from ..errors import RouteError
from ..evaluate import evaluate
from ..overrides import OVERRIDE_NAMES, with_overrides
from ..params import POLICIES, params_from_scenario
from ..plan import Plan, parse_sorties, read_document, routes_from_plan, vehicles_from_plan
from ..report import plan_report
from .options import EXIT_INFEASIBLE, parse_sets, read_scenario, scenario_map, scenario_parent


def add(sub) -> None:
    """The ``evaluate`` parser: SCENARIO, then exactly one of --routes and --plan."""
    parser = sub.add_parser(
        "evaluate", parents=[scenario_parent()],
        help="evaluate a route set with the reference evaluator",
        description="Schedule and cost a given route set with the NumPy reference evaluator: "
                    "per-UAV distance, times and battery, each inspection's start and "
                    "penalty, the cost split and every violated constraint.",
        epilog='Example: jaxga evaluate factory20-open --routes "0-2-16-6-3-4-13-0;'
               '0-14-5-11-19-7-18-8-10-17-0;0-15-12-9-20-1-0"; or jaxga evaluate '
               "factory20 --plan results/factory20/plan.json",
    )
    routes = parser.add_mutually_exclusive_group(required=True)
    routes.add_argument("--routes", metavar="ROUTES",
                        help='routes by point id, ";" between UAVs, e.g. "0-2-16-0;0-14-5-0"; '
                             "with several centres or UAV types each route leads with its "
                             'own: "north/quad-s: 0-2-16-0; south/quad-l: 0-14-5-0"')
    routes.add_argument("--plan", metavar="FILE",
                        help="read the routes from a plan document: a plan.json written by "
                             "solve --out, or the best plan of a solve.json (only its routes "
                             "are read)")
    parser.add_argument("--policy", choices=POLICIES,
                        help="timing policy (default: the scenario's)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", type=str,
                        help=f"override a parameter; names: {', '.join(OVERRIDE_NAMES)} "
                             "(with several UAV types, a type's own as NAME@TYPE)")
    parser.set_defaults(run=run)


def run(args) -> int:
    """Evaluate the routes and print the plan (exit 3 when it may not be flown)."""
    scenario = read_scenario(args)
    params = with_overrides(params_from_scenario(scenario), parse_sets(args.set),
                            scenario.type_names)
    routes, vehicles = (parse_sorties(args.routes) if args.routes is not None
                        else _plan_routes(args.plan))
    plan = evaluate(scenario, routes, params=params, policy=args.policy,
                    flight_map=scenario_map(args, scenario), vehicles=vehicles)
    return print_plan(plan, args.json)


def _plan_routes(path: str) -> tuple[list[list[int]], list[tuple[str | None, str | None]]]:
    """The routes of the plan file of --plan and their (centre, type); its errors name the
    option."""
    try:
        document = read_document(path)
        return routes_from_plan(document, path), vehicles_from_plan(document)
    except RouteError as exc:
        raise RouteError(f"--plan {exc}") from None


def print_plan(plan: Plan, as_json: bool) -> int:
    """Print a plan (its document with ``as_json``), warning when it is infeasible; returns
    the exit code."""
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
