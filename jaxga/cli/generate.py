"""``jaxga generate``: a random factory scenario with a known feasible plan."""

from __future__ import annotations

import json

from ..generate import format_routes, generate, write_scenario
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
    parser.add_argument("--out", required=True, metavar="FILE.toml",
                        help="scenario file to write (atomically)")
    parser.add_argument("--json", action="store_true",
                        help="print what was written as one JSON document")
    parser.set_defaults(run=run)


def run(args) -> int:
    """Generate the scenario, write it and say what was written."""
    check_file("--out", args.out)
    document, plan = generate(args.points, args.seed)
    path = write_scenario(args.out, document, plan,
                          comments=[f"jaxga generate --points {args.points} --seed {args.seed}"])
    summary = {"path": str(path), "name": document["name"], "points": args.points,
               "fleet": document["fleet"]["size"], "uavs": len(plan),
               "plan": format_routes(plan)}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"wrote {path}: {args.points} points, fleet {summary['fleet']}; a feasible plan "
              f"with {len(plan)} UAVs: {summary['plan']}")
    return 0
