"""Several security centres and UAV types: jaxga's memetic search against OR-Tools at equal time.

Instances: ``factory20-two-centres`` (shipped) and ``jaxga generate``'s factories with
``--depots 2 --types 2`` (default 50 and 100 points, seed 11), under their policy ``wait``
and under ``flexible``. Planners, on jaxga's A* distance matrix:

- ``jaxga``: ``jaxga.solve(variant="memetic", seeds=4)`` with ``time_limit`` the budget (its GA
  run time; compilation is reported apart) and no stall stop, every seed's plan kept;
- ``OR-Tools``: the model of ``benchmarks/solvers.py`` with a depot per vehicle (its centre)
  and its type's speed, battery, fixed cost, flight and inspection rates, and the points'
  allowed types: under ``flexible`` the fuzzy-window model, under ``wait`` the same with a
  hard lower bound s_i (no early start: the ``wait`` policy's feasible set); the same budget
  of wall time.

Every plan is scored by jaxga's reference evaluator (routes flown by the UAVs each planner
gave them), under the instance's policy. The table gives the known plan (generated
factories), the best and worst of jaxga's seeds, and OR-Tools, as cost (UAVs by type).
Run: ``python benchmarks/fleets.py [--points 50 100] [--budget SECONDS]``.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import jaxga  # first: it sets up the host devices before JAX starts
import numpy as np
from jaxga.fleets import fleet_uavs, row_vehicle, type_params
from jaxga.generate import generate
from jaxga.params import params_from_scenario
from jaxga.scenario_io import scenario_from_document

from common import peer_record, write_result
from solvers import ortools_plan

SEEDS = 4
POLICIES = ("wait", "flexible")
SCENARIO = "factory20-two-centres"


def _uavs(plan) -> str:
    """A plan's UAVs by type, e.g. ``2 quad-s + 1 quad-l``."""
    count = Counter(r.uav_type for r in plan.routes)
    return " + ".join(f"{k} {t}" for t, k in count.items())


def _record(plan) -> dict:
    return {"cost": plan.cost, "uavs": plan.uavs, "by_type": _uavs(plan),
            "feasible": plan.feasible, "violations": len(plan.violations)}


def jaxga_runs(scenario, fm, policy: str, budget: float) -> dict:
    """Each seed's plan of one memetic batch given ``budget`` seconds of GA run time."""
    started = time.perf_counter()
    result = jaxga.solve(scenario, seeds=SEEDS, policy=policy, time_limit=budget,
                         generations=10**6, patience=10**6, flight_map=fm)
    return {"wall_s": time.perf_counter() - started, "run_s": result.run_s,
            "compile_s": result.compile_s, "generations": result.generations_done,
            "seeds": [_record(p) for p in result.plans]}


def ortools_run(scenario, fm, policy: str, budget: float) -> dict:
    """OR-Tools' plan with a vehicle per UAV of the fleet, scored by the oracle."""
    params = params_from_scenario(scenario)
    allowed = scenario.point_types or [None] * scenario.n
    typed = [type_params(params, scenario, t) for t in range(len(scenario.type_names))]
    vehicles = [(scenario.centre_node(centre), typed[t],
                 np.array([k is None or scenario.type_names[t] in k for k in allowed]))
                for centre, t, _ in fleet_uavs(scenario)]
    routes, wall, objective = ortools_plan(fm.distances, params, budget,
                                           fuzzy=policy != "wait", vehicles=vehicles)
    if routes is None:
        return {"wall_s": wall, "objective": None}
    flown = [(row_vehicle(scenario, v), r) for v, r in enumerate(routes) if r]
    ids = [[int(scenario.node_ids[i]) for i in r] for _, r in flown]
    plan = jaxga.evaluate(scenario, ids, policy=policy, flight_map=fm, with_paths=False,
                          vehicles=[v for v, _ in flown])
    return {"wall_s": wall, "objective": objective, **_record(plan)}


def instance(scenario, policy: str, budget: float, known=None) -> dict:
    """Every planner on one scenario under ``policy``."""
    fm = jaxga.flight_map(scenario)
    record = {"scenario": scenario.name, "points": scenario.n, "policy": policy,
              "uavs": len(fleet_uavs(scenario)), "kinds": len(set(fleet_uavs(scenario)))}
    if known is not None:
        record["known"] = _record(jaxga.evaluate(scenario, known, policy=policy, flight_map=fm,
                                                 with_paths=False,
                                                 vehicles=[("c1", "t1")] * len(known)))
    record["jaxga"] = jaxga_runs(scenario, fm, policy, budget)
    record["ortools"] = ortools_run(scenario, fm, policy, budget)
    print(f"{scenario.name} ({policy}): done", flush=True)
    return record


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, nargs="+", default=[50, 100])
    parser.add_argument("--seed", type=int, default=11, help="seed of jaxga generate")
    parser.add_argument("--budget", type=float, default=30.0,
                        help="seconds of search per planner and instance")
    args = parser.parse_args()
    cases = [(jaxga.load_scenario(SCENARIO), None)]
    for points in args.points:
        generated = generate(points, args.seed, depots=2, types=2)
        cases.append((scenario_from_document(generated.document), generated.plan))
    records = [instance(scenario, policy, args.budget, known)
               for scenario, known in cases for policy in POLICIES]
    path = write_result("fleets", {"budget_s": args.budget, "seeds": SEEDS, **peer_record(),
                                   "instances": records})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
