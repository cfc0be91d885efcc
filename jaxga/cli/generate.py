"""``jaxga generate``: a random factory scenario with a known feasible plan."""

from __future__ import annotations

import json

from ..generate import format_routes, generate, write_scenario
from ..generate.document import known_vehicle
from ..scenario_io import scenario_from_document
from .outputs import check_file


def add(sub) -> None:
    """The ``generate`` parser."""
    parser = sub.add_parser(
        "generate", help="write a random factory scenario with a known feasible plan",
        description="Write a random but realistic factory scenario: halls, stacks and no-fly "
                    "zones on a 100 x 100 x 50 m grid, points on the ground, beside walls, on "
                    "roofs and around stacks, 30-60 s inspections, the paper's fleet and costs. "
                    "Its windows are built around a plan that is feasible under the policies "
                    "wait, no_wait and flexible; the file's leading comments give it. The same "
                    "seed gives the same file.",
        epilog="Example: jaxga generate --points 50 --seed 3 --out plant50.toml; then "
               'jaxga evaluate plant50.toml --routes "<the known feasible plan in its first '
               'lines>" or jaxga solve plant50.toml.',
    )
    parser.add_argument("--points", type=int, required=True, metavar="N", help="inspection points")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    parser.add_argument("--depots", type=int, default=1, metavar="D",
                        help="security centres c1..cD (default 1: a single [depot]); the "
                             "known plan flies from c1")
    parser.add_argument("--types", type=int, default=1, metavar="T",
                        help="UAV types t1..tT (default 1: the paper's fleet); t2 on are "
                             "faster, with larger batteries and dearer rates, 1-2 of each at "
                             "every centre; the known plan flies t1")
    parser.add_argument("--out", required=True, metavar="FILE.toml",
                        help="scenario file to write (atomically)")
    parser.add_argument("--json", action="store_true",
                        help="print what was written as one JSON document")
    parser.set_defaults(run=run)


def run(args) -> int:
    """Generate the scenario, write it and say what was written."""
    check_file("--out", args.out)
    document, plan = generate(args.points, args.seed, depots=args.depots, types=args.types)
    options = "".join(f" --{name} {getattr(args, name)}" for name in ("depots", "types")
                      if getattr(args, name) != 1)
    path = write_scenario(args.out, document, plan, comments=[
        f"jaxga generate --points {args.points} --seed {args.seed}{options}"])
    scenario = scenario_from_document(document)
    summary = {"path": str(path), "name": document["name"], "points": args.points,
               "fleet": scenario.fleet.size, "uavs": len(plan),
               "plan": format_routes(plan, known_vehicle(document))}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"wrote {path}: {args.points} points, fleet {summary['fleet']}; a feasible plan "
              f"with {len(plan)} UAVs: {summary['plan']}")
    return 0
