"""Large generated factories: jaxga's memetic search against OR-Tools and PyVRP, a budget each.

Instances: ``jaxga generate``'s factories of ``--points`` points (default 100 and 200), one per
``--instances`` seed, policy ``wait``, each with the generator's known feasible plan. Planners,
all on jaxga's A* distance matrix:

- ``jaxga``: ``jaxga.solve(variant="memetic", seeds=4)`` with ``time_limit`` the budget (its GA
  run time; compilation is reported apart) and no stall stop, every seed's plan kept, with
  the default options (from 100 points on, on short routes, route removal by the ejection pool:
  docs/algorithm.md); with ``--pool-steps N``, also the same call with
  ``jaxga.SearchConfig(pool_steps=N)`` (0: without the pool);
- ``OR-Tools fuzzy`` and ``PyVRP``: the models of ``benchmarks/solvers.py``, each given the
  same budget of wall time.

Every plan is scored by jaxga's reference evaluator under ``wait``. The table gives the known
plan, the best and worst of jaxga's seeds, and each peer, as cost (UAVs).
Run: ``python benchmarks/large.py [--points 100 200] [--instances 11] [--budget SECONDS]
[--pool-steps N]``.
"""

from __future__ import annotations

import argparse
import time

import jaxga  # first: it sets up the host devices before JAX starts
from jaxga.generate import generate
from jaxga.params import params_from_scenario
from jaxga.scenario_io import scenario_from_document

from common import peer_record, write_result
from solvers import scored, solved

SEEDS = 4
PEERS = ("ortools_fuzzy", "pyvrp")
POLICY = "wait"


def _score(scenario, fm, params, routes) -> dict | None:
    """Cost, UAVs and feasibility of routes (node indices 1..n) under :data:`POLICY`."""
    return scored(scenario, fm, params, routes)[POLICY]


def jaxga_runs(scenario, fm, budget: float, pool_steps: int | None = None) -> dict:
    """Each seed's plan of one memetic batch given ``budget`` seconds of GA run time, and
    the steps of its pool (None: the default's)."""
    started = time.perf_counter()
    result = jaxga.solve(scenario, variant="memetic", seeds=SEEDS, time_limit=budget,
                         generations=10**6, patience=10**6, flight_map=fm,
                         search=jaxga.SearchConfig(pool_steps=pool_steps))
    return {"pool_steps": result.config.search.pool_steps,
            "wall_s": time.perf_counter() - started, "run_s": result.run_s,
            "compile_s": result.compile_s, "generations": result.generations_done,
            "seeds": [{"cost": p.cost, "uavs": p.uavs, "feasible": p.feasible}
                      for p in result.plans]}


def instance(points: int, seed: int, budget: float, pool_steps: int | None) -> dict:
    """Every planner on the generated factory of ``points`` points and ``seed``."""
    generated = generate(points, seed, policy=POLICY)
    scenario = scenario_from_document(generated.document)
    fm = jaxga.flight_map(scenario)
    params = params_from_scenario(scenario)
    index_of = {int(pid): k for k, pid in enumerate(scenario.node_ids)}
    known = [[index_of[pid] for pid in route] for route in generated.plan]
    record = {"points": points, "seed": seed, "known": _score(scenario, fm, params, known),
              "jaxga": jaxga_runs(scenario, fm, budget)}
    print(f"{scenario.name}: jaxga done", flush=True)
    if pool_steps is not None:
        record["jaxga_pool"] = jaxga_runs(scenario, fm, budget, pool_steps)
        print(f"{scenario.name}: jaxga with pool_steps {pool_steps} done", flush=True)
    for name in PEERS:
        routes, wall, objective = solved(name, scenario, fm, params, budget)
        record[name] = {"wall_s": wall, "objective": objective,
                        **(_score(scenario, fm, params, routes) or {})}
        print(f"{scenario.name}: {name} done ({wall:.0f} s)", flush=True)
    return record


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, nargs="+", default=[100, 200])
    parser.add_argument("--instances", type=int, nargs="+", default=[11],
                        help="seeds of jaxga generate, one instance each")
    parser.add_argument("--budget", type=float, default=100.0,
                        help="seconds of search per planner and instance")
    parser.add_argument("--pool-steps", type=int, default=None,
                        help="also run jaxga with route removal by an ejection pool of this "
                             "many steps (0: without the pool)")
    args = parser.parse_args()
    records = [instance(points, seed, args.budget, args.pool_steps)
               for points in args.points for seed in args.instances]
    path = write_result("large", {
        "budget_s": args.budget, "seeds": SEEDS, "policy": POLICY, **peer_record(),
        "instances": records})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
