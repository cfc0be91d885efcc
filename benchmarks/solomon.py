"""Solomon's VRPTW benchmark: jaxga beside the best known values, PyVRP and OR-Tools.

Instances: Solomon's 56 files (C1, C2, R1, R2, RC1, RC2; ``--data`` holds them with
``bks.csv`` and ``optimal_small.csv``), read by ``jaxga.read_solomon`` (docs/solomon.md):

- 100 customers: double-precision distances, the hierarchical objective (vehicles, then
  distance), against ``bks.csv``'s hierarchical rows;
- ``--customers 25`` or ``50``: the first customers, distances truncated to one decimal and the
  distance objective, against ``optimal_small.csv`` (the exact methods' convention).

Planners, each given ``--budget`` seconds per instance:

- ``jaxga``: ``jaxga.solve(variant="memetic", seeds=4)`` with ``time_limit`` the budget (its GA
  run time; compilation is reported apart, and paid once per shape: instances of one class
  share it), checked after every generation, and no stall stop; the best of the 4 seeds, and
  the worst;
- ``PyVRP`` (HGS): the instance as a VRPTW model (windows, service times, demands, capacity,
  25 vehicles with the fixed cost of the objective), distances and times in integer units
  of 1e-3 (durations rounded up, so its schedules hold in exact arithmetic), seed 0;
- ``OR-Tools``: routing with a time dimension (hard windows, waiting allowed) and a capacity
  dimension, the same fixed cost per vehicle and integer units, path-cheapest-arc then
  guided local search.

Every plan is scored by jaxga's reference evaluator: vehicles, distance (rounded to 2
decimals, the literature's convention for double precision), feasibility.
Run: ``python benchmarks/solomon.py [--budget SECONDS] [--customers 25|50|100]
[--instances C101 R201 ...] [--data DIR] [--no-peers] [--update]``; it writes
``benchmarks/results/solomon<customers>-<budget>s.json``, a file per cut and budget. With
``--update``, the instances run replace theirs in that file, the others stay as they were
measured (each record holds its date); with ``--no-peers`` as well, a rerun instance keeps
its peers' earlier plans, and their date.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import math
import time
from pathlib import Path

import jaxga  # first: it sets up the host devices before JAX starts
import numpy as np
import pyvrp
from jaxga.params import params_from_scenario
from ortools.constraint_solver import pywrapcp, routing_enums_pb2
from pyvrp.stop import MaxRuntime

from common import RESULTS, peer_record, write_result

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "solomon"
SEEDS = 4
UNITS = 1000  # integer units per unit of distance or time, both peers
CLASSES = ("C1", "C2", "R1", "R2", "RC1", "RC2")


def instance_names(data: Path) -> list[str]:
    """The 56 instance names of ``data``, class by class."""
    return sorted((p.stem for p in data.glob("*.txt")), key=class_order)


def class_order(name: str) -> tuple[int, str]:
    """The sort key of an instance name: class by class (C1, C2, R1...), then by name."""
    return CLASSES.index(solomon_class(name)), name


def solomon_class(name: str) -> str:
    """``C1``, ``R2``, ``RC1``... of an instance name (``RC101`` -> ``RC1``)."""
    return name.rstrip("0123456789") + name[len(name.rstrip("0123456789"))]


def references(data: Path, customers: int) -> dict[str, dict]:
    """Best known vehicles and distance per instance for ``customers``."""
    if customers == 100:
        rows = [r for r in csv.DictReader((data / "bks.csv").open())
                if r["objective"] == "hierarchical"]
    else:
        rows = [r for r in csv.DictReader((data / "optimal_small.csv").open())
                if int(r["customers"]) == customers]
    return {r["instance"]: {"vehicles": int(r["vehicles"]), "distance": float(r["distance"])}
            for r in rows}


def scenario_of(data: Path, name: str, customers: int):
    """The instance as a scenario, in the convention of its reference values."""
    if customers == 100:
        return jaxga.read_solomon(data / f"{name}.txt")
    return jaxga.read_solomon(data / f"{name}.txt", customers=customers, distances="truncated",
                              objective="distance")


def score(scenario, routes: list[list[int]] | None) -> dict | None:
    """Vehicles, distance and feasibility of routes of point ids, by jaxga's evaluator."""
    if routes is None:
        return None
    plan = jaxga.evaluate(scenario, routes, with_paths=False)
    return {"vehicles": plan.uavs, "distance": round(plan.distance, 2), "feasible": plan.feasible}


def jaxga_runs(scenario, budget: float) -> dict:
    """Each seed's plan of one memetic batch given ``budget`` seconds of GA run time."""
    started = time.perf_counter()
    result = jaxga.solve(scenario, variant="memetic", seeds=SEEDS, time_limit=budget,
                         generations=10**6, patience=10**6, chunk=1)
    plans = [{"vehicles": p.uavs, "distance": round(p.distance, 2), "feasible": p.feasible}
             for p in result.plans]
    return {"pool_steps": result.config.search.pool_steps,
            "wall_s": time.perf_counter() - started, "run_s": result.run_s,
            "compile_s": result.compile_s, "generations": result.generations_done,
            "route_points": result.config.max_route_points, "seeds": plans}


def _integer(x) -> np.ndarray:
    return np.rint(np.asarray(x, dtype=np.float64) * UNITS).astype(np.int64)


def pyvrp_routes(scenario, budget: float) -> tuple[list[list[int]] | None, float]:
    """PyVRP's plan (routes of point ids) and its wall seconds."""
    p = params_from_scenario(scenario)
    d = scenario.distances
    model = pyvrp.Model()
    where = [model.add_location(x=float(x), y=float(y)) for x, y in scenario.node_positions]
    horizon = int(_integer(p.tolerance_end.max() + p.service.max() + 2 * d.max()))
    model.add_depot(where[0], tw_early=0, tw_late=horizon)
    for i in range(scenario.n):
        model.add_client(where[i + 1], delivery=int(p.load[i]),
                         service_duration=int(_integer(p.service[i])),
                         tw_early=int(_integer(p.tolerance_start[i])),
                         tw_late=int(_integer(p.tolerance_end[i])))
    model.add_vehicle_type(num_available=int(p.fleet), capacity=int(p.capacity),
                           fixed_cost=int(_integer(p.fixed)))
    for a in range(scenario.n + 1):
        for b in range(scenario.n + 1):
            if a != b:
                model.add_edge(where[a], where[b], distance=int(_integer(d[a, b])),
                               duration=int(math.ceil(d[a, b] * UNITS - 1e-6)))
    started = time.perf_counter()
    result = model.solve(stop=MaxRuntime(budget), seed=0, display=False)
    wall = time.perf_counter() - started
    if not result.is_feasible():
        return None, wall
    ids = scenario.node_ids
    return [[int(ids[a.idx + 1]) for a in route if a.is_client()]
            for route in result.best.routes()], wall


def ortools_routes(scenario, budget: float) -> tuple[list[list[int]] | None, float]:
    """OR-Tools' plan (routes of point ids) and its wall seconds."""
    p = params_from_scenario(scenario)
    n, fleet, d = scenario.n, int(p.fleet), scenario.distances
    service = np.concatenate([[0.0], p.service])
    load = np.concatenate([[0], p.load.astype(int)])
    transit = np.ceil((d + service[:, None]) * UNITS - 1e-6).astype(np.int64)
    arc = _integer(d)
    manager = pywrapcp.RoutingIndexManager(n + 1, fleet, 0)
    routing = pywrapcp.RoutingModel(manager)
    node = manager.IndexToNode
    routing.SetArcCostEvaluatorOfAllVehicles(routing.RegisterTransitCallback(
        lambda i, j: int(arc[node(i), node(j)])))
    routing.SetFixedCostOfAllVehicles(int(_integer(p.fixed)))
    horizon = int(_integer(p.tolerance_end.max() + p.service.max() + 2 * d.max()))
    routing.AddDimension(routing.RegisterTransitCallback(
        lambda i, j: int(transit[node(i), node(j)])), horizon, horizon, False, "time")
    clock = routing.GetDimensionOrDie("time")
    for i in range(n):
        clock.CumulVar(manager.NodeToIndex(i + 1)).SetRange(
            int(_integer(p.tolerance_start[i])), int(_integer(p.tolerance_end[i])))
    routing.AddDimensionWithVehicleCapacity(routing.RegisterUnaryTransitCallback(
        lambda i: int(load[node(i)])), 0, [int(p.capacity)] * fleet, True, "load")
    search = pywrapcp.DefaultRoutingSearchParameters()
    search.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    search.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH)
    search.time_limit.FromMilliseconds(int(budget * 1000))
    started = time.perf_counter()
    solution = routing.SolveWithParameters(search)
    wall = time.perf_counter() - started
    if solution is None:
        return None, wall
    ids, routes = scenario.node_ids, []
    for v in range(fleet):
        index, route = solution.Value(routing.NextVar(routing.Start(v))), []
        while not routing.IsEnd(index):
            route.append(int(ids[node(index)]))
            index = solution.Value(routing.NextVar(index))
        routes.append(route)
    return [r for r in routes if r], wall


def instance(data: Path, name: str, customers: int, budget: float, peers: bool) -> dict:
    """Every planner on one instance."""
    scenario = scenario_of(data, name, customers)
    record = {"instance": name, "class": solomon_class(name), "jaxga": jaxga_runs(scenario, budget)}
    for planner, solver in (("pyvrp", pyvrp_routes), ("ortools", ortools_routes)):
        if peers:
            routes, wall = solver(scenario, budget)
            record[planner] = {"wall_s": wall, "plan": score(scenario, routes)}
    best = min(record["jaxga"]["seeds"], key=lambda s: (not s["feasible"], s["vehicles"],
                                                         s["distance"]))
    print(f"{name}: jaxga {best['vehicles']} / {best['distance']}"
          + "".join(f", {k} {record[k]['plan']}" for k in ("pyvrp", "ortools") if k in record),
          flush=True)
    return record


def results_name(customers: int, budget: float) -> str:
    """The results file's name of a cut and a budget: ``solomon100-60s``..."""
    return f"solomon{customers}-{budget:g}s"


def earlier_results(name: str) -> dict:
    """The results file ``benchmarks/results/<name>.json`` ({} if there is none; its name
    holds the cut and the budget), each of its records with its date (a record without one
    is as old as the file); a file of another number of seeds is refused."""
    path = RESULTS / f"{name}.json"
    if not path.is_file():
        return {}
    doc = json.loads(path.read_text())
    if doc["seeds"] != SEEDS:
        raise SystemExit(f"--update: {path} holds {doc['seeds']} seeds, not {SEEDS}")
    return {**doc, "instances": [{"date": doc["date"], **r} for r in doc["instances"]]}


def updated(record: dict, before: dict, peers: bool, today: str) -> dict:
    """An instance's new ``record``, dated ``today``; where the peers did not run
    (``peers`` False), with their plans of its earlier record ``before``, if any, and the
    date of those plans."""
    kept = {k: before[k] for k in ("pyvrp", "ortools") if not peers and k in before}
    if kept:
        kept["peers_date"] = before.get("peers_date", before["date"])
    return {**record, **kept, "date": today}


def in_order(records: dict[str, dict]) -> list[dict]:
    """Records by instance name, class by class as :func:`instance_names` orders them."""
    return [records[k] for k in sorted(records, key=class_order)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DATA,
                        help="the folder of the instance files, bks.csv and optimal_small.csv")
    parser.add_argument("--budget", type=float, default=10.0,
                        help="seconds per planner and instance (default 10)")
    parser.add_argument("--customers", type=int, choices=(25, 50, 100), default=100)
    parser.add_argument("--instances", nargs="+", help="instance names (default: all 56)")
    parser.add_argument("--no-peers", dest="peers", action="store_false",
                        help="jaxga only")
    parser.add_argument("--update", action="store_true",
                        help="replace only these instances' records in the results file")
    args = parser.parse_args()
    if not (args.data / "bks.csv").is_file():
        parser.error(f"--data {args.data}: no bks.csv there (give the Solomon data folder)")
    reference = references(args.data, args.customers)
    names = args.instances or instance_names(args.data)
    name = results_name(args.customers, args.budget)
    earlier = earlier_results(name) if args.update else {}
    records = {r["instance"]: r for r in earlier.get("instances", [])}
    # The peers' versions are those of the plans kept, where the peers do not run.
    versions = {} if args.peers or not earlier else {"peer_versions": earlier["peer_versions"]}
    today = datetime.date.today().isoformat()
    for instance_name in names:  # the file is rewritten after each: a stopped run keeps them
        record = {**instance(args.data, instance_name, args.customers, args.budget, args.peers),
                  "reference": reference[instance_name]}
        records[instance_name] = updated(record, records.get(instance_name, {}), args.peers,
                                         today)
        path = write_result(name, {
            "budget_s": args.budget, "seeds": SEEDS, "customers": args.customers,
            **peer_record(), **versions, "instances": in_order(records)})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
