"""``jaxga info``: a scenario, its A* distance matrix and its feasibility checks."""

from __future__ import annotations

import json

from ..diagnose import check_scenario, fleet_lower_bound
from ..params import params_from_scenario
from ..report import distance_table, scenario_summary
from .options import read_scenario, scenario_map, scenario_parent


def add(sub) -> None:
    """The ``info`` parser."""
    parser = sub.add_parser(
        "info", parents=[scenario_parent()], help="show a scenario and its A* distance matrix",
        description="Show the scenario's map, fleet, costs and points, and the A* distance "
                    "matrix between the depot and the points (metres).",
    )
    parser.set_defaults(run=run)


def run(args) -> int:
    """Print the scenario, its distances and the feasibility checks (or their document)."""
    scenario = read_scenario(args)
    fm = scenario_map(args, scenario)
    params = params_from_scenario(scenario)
    if scenario.mixed:  # the checks model one centre and one UAV type
        findings, bound = [], None
    else:
        findings = check_scenario(scenario, flight_map=fm)
        bound = fleet_lower_bound(params, fm.distances)
    if args.json:
        print(json.dumps({**scenario.to_document(), "ids": scenario.node_ids.tolist(),
                          "distances": fm.distances.tolist(), "fleet_lower_bound": bound,
                          "findings": [{"point": f.point, "reason": f.reason} for f in findings]}))
        return 0
    print(scenario_summary(scenario))
    print()
    labels = scenario.node_ids.tolist()
    if scenario.centres:  # named centres: row 0 and the rows after the points
        labels = [scenario.centre_ids[0], *labels[1:scenario.n + 1], *scenario.centre_ids[1:]]
    print(distance_table(labels, fm.distances))
    if bound is None:
        print("\nfeasibility checks: not made (they model one centre and one UAV type)")
        return 0
    print(f"\nfeasibility checks: any plan needs at least {bound} UAV(s) "
          f"({int(params.fleet)} available); "
          + ("no point is impossible to serve" if not findings else
             f"{len(findings)} finding(s):\n" + "\n".join(f"  {f}" for f in findings)))
    return 0
