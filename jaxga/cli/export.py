"""``jaxga export``: a plan file written for flight software (CSV, GeoJSON, QGroundControl)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from ..distances import flight_map
from ..errors import ParameterError, RouteError
from ..evaluate import evaluate
from ..export import FORMATS, Origin, export
from ..overrides import with_overrides
from ..params import params_from_scenario
from ..plan import read_document, routes_from_plan, vehicles_from_plan
from ..request import read_source
from ..scenario_io import load_scenario
from .outputs import check_folder, wrote
from .options import parse_sets, scenario_help


def add(sub) -> None:
    """The ``export`` parser."""
    parser = sub.add_parser(
        "export", help="write a plan for flight software: waypoint CSV, GeoJSON or QGC missions",
        description="Write a plan (the plan.json of solve --out) as what flight software reads: "
                    "csv: every waypoint of each UAV's A* path with its time and event; "
                    "geojson: routes, inspections and obstacles on the globe; qgc: one "
                    "QGroundControl mission (.plan) per UAV, with the no-fly zones as a "
                    "geofence. The plan's routes are scheduled again by the reference "
                    "evaluator under the plan's policy and parameters.",
        epilog="Example: jaxga export results/factory20/plan.json --format qgc "
               "--origin 31.2304,121.4737,4 --out missions/",
    )
    parser.add_argument("plan", metavar="PLAN.json", help="a plan.json written by solve --out")
    parser.add_argument("--format", required=True, choices=FORMATS,
                        help="csv (columns uav, type, depot, x, y, z, t, event, point), "
                             "geojson (RFC 7946) or qgc (QGroundControl .plan, one per UAV)")
    parser.add_argument("--origin", metavar="LAT,LON,ALT",
                        help="where the grid's corner (0, 0, 0) lies: latitude and longitude in "
                             "degrees, altitude in metres above sea level (needed by geojson "
                             "and qgc; x points east, y north)")
    parser.add_argument("--scenario", metavar="SCENARIO",
                        help="the plan's scenario (default: the one its request names); "
                             + scenario_help())
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="the plan's parameters (default: those its request recorded, "
                             "when the solve ran one setting)")
    parser.add_argument("--out", metavar="DIR",
                        help="folder to write into (default: the plan file's folder)")
    parser.set_defaults(run=run)


def run(args) -> int:
    """Schedule the plan's routes again and write them in the chosen format."""
    document = read_document(args.plan)
    routes = routes_from_plan(document, args.plan)  # refuses anything but a plan document
    request = document.get("request") if isinstance(document.get("request"), Mapping) else {}
    entry = request.get("scenario") if isinstance(request.get("scenario"), Mapping) else {}
    source = args.scenario or entry.get("source")
    if not source:
        raise RouteError(f"{args.plan}: names no scenario (no request.scenario.source); "
                         "give --scenario")
    scenario = load_scenario(source) if args.scenario else read_source(entry)
    recorded = entry.get("fingerprint")
    if recorded and not args.scenario and scenario.fingerprint() != recorded:
        raise RouteError(f"{args.plan}: the scenario {source} changed since the plan was made "
                         f"(fingerprint {scenario.fingerprint()}, recorded {recorded}); give "
                         "--scenario to export onto it anyway")
    params = params_from_scenario(scenario)
    setting = request.get("params")
    if args.set:
        params = with_overrides(params, parse_sets(args.set), scenario.type_names)
    elif isinstance(setting, Mapping):  # the one setting the solve ran
        params = with_overrides(params, setting, scenario.type_names)
    elif isinstance(setting, list):
        raise ParameterError(f"{args.plan}: its solve ran {len(setting)} parameter settings; "
                             "name the plan's with --set NAME=VALUE")
    fm = flight_map(scenario)
    plan = evaluate(scenario, routes, params=params, policy=document.get("policy"),
                    flight_map=fm, vehicles=vehicles_from_plan(document))
    out = check_folder("--out", args.out or Path(args.plan).parent)
    origin = None if args.origin is None else Origin.parse(args.origin)
    print(wrote(out, export(plan, scenario, fm, args.format, out, origin)))
    return 0
