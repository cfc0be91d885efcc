"""Solution quality against real routing solvers: OR-Tools and PyVRP next to jaxga.

Instances: factory20-open and factory20 at their own parameters, and every setting of the
paper study (``jaxga.paper.PAPER_SWEEPS``, 16 settings, one at a time) on factory20-open. All
planners get jaxga's A* distance matrix (``jaxga.flight_map``). Planners:

- ``jaxga``: the best of 10 seeds of the paper's GA (policy ``wait``, population 300 x 200,
  optimal split, fleet descent off, as in the paper study); the 16 settings as one batched
  call, factory20 as another;
- ``jaxga + descent`` (the two scenarios): the same with jaxga's fleet descent (the GA again
  with one UAV fewer while that pays);
- ``jaxga flexible`` (the two scenarios): the same with descent under policy ``flexible``,
  greedy split (the optimal split under ``flexible`` is about 12 x slower, see BENCHMARKS.md);
- ``OR-Tools fuzzy``: the routing library with the fuzzy-window model: a time dimension whose
  cumul is the start of inspection, transit = flight + inspection at the origin, slack =
  in-air waiting; hard range [S_i, E_i]; soft lower bound s_i at theta1 per second and soft
  upper bound e_i at theta2 per second; fixed cost C_e per UAV, C_d per metre on arcs, T
  vehicles. The battery, ``flight/alpha + hover/delta <= 1`` with hover = airborne time -
  flight, is one linear constraint per vehicle added to the CP solver: ``span + flight
  (delta/alpha - 1) <= delta``, span = return - take-off of the time dimension (no slack at
  the take-off) and flight the end cumul of a second dimension of flight seconds; it holds
  for the schedule OR-Tools picks;
- ``OR-Tools wait`` (the two scenarios): the same model with a hard lower bound s_i instead
  of the soft one (no early start: the ``wait`` policy's feasible set);
- ``PyVRP``: agreed windows [s_i, e_i] as hard time windows, service times, fixed cost, C_d per
  unit of distance, T vehicles; the battery as a route-duration limit (``shift_duration``) of
  min(alpha, delta) seconds, which suffices (battery <= duration / min(alpha, delta)) and is
  all PyVRP can express: it has no hover/flight split.

Times are integers of 0.01 s (travel times rounded up, so a peer's schedule is never faster
than the real one); OR-Tools costs are integers of 1e-6 yuan, PyVRP's of 1e-5 yuan with
distances in centimetres. Every plan, jaxga's included, is scored by jaxga's reference
evaluator under policy ``wait`` and under ``flexible``. A solver's wall time is its solve
call; jaxga's is the GA run time of its call, shared out per setting.
Run: ``python benchmarks/solvers.py [--time-limit SECONDS]``.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from importlib.metadata import version

import jaxga  # first: it sets up the host devices before JAX starts
import numpy as np
import pyvrp
from jaxga.paper import PAPER_SWEEPS
from jaxga.overrides import with_overrides
from jaxga.params import params_from_scenario
from jaxga.sweep import sweep_settings
from ortools.constraint_solver import pywrapcp, routing_enums_pb2
from pyvrp.stop import MaxRuntime

from common import write_result

SWEEP_SCENARIO = "factory20-open"
SCENARIO_SOLVERS = ("ortools_fuzzy", "ortools_wait", "pyvrp")
SWEEP_SOLVERS = ("ortools_fuzzy", "pyvrp")
SEEDS, POPULATION, GENERATIONS = 10, 300, 200
TIME_UNITS = 100              # time units per second, both solvers
ORTOOLS_COST_UNITS = 10**6    # OR-Tools cost units per yuan
PYVRP_DISTANCE_UNITS = 100    # PyVRP distance units per metre
PYVRP_COST_UNITS = 10**5      # PyVRP cost units per yuan
BATTERY_UNITS = 1000          # fixed-point scale of the battery constraint's coefficient
POLICIES = ("wait", "flexible")


def _seconds(x) -> int:
    """Seconds as integer time units, rounded to nearest (window bounds, service)."""
    return int(round(float(x) * TIME_UNITS))


def _horizon(distances: np.ndarray, p) -> int:
    """Time units past which no plan needs to run: the latest tolerance end plus the longest
    inspection and two of the longest legs."""
    return int(math.ceil((float(p.tolerance_end.max()) + float(p.service.max())
                          + 2 * distances.max() / float(p.speed)) * TIME_UNITS))


def ortools_plan(distances: np.ndarray, p, time_limit: float, *, fuzzy: bool,
                 trace: list | None = None, vehicles: list | None = None
                 ) -> tuple[list[list[int]] | None, float, float | None]:
    """Solve one instance with OR-Tools routing (the model of the module docstring).

    Args:
        distances: (N, N) metres, node 0 the depot, then the points (then other centres).
        p: a :class:`jaxga.Params`.
        time_limit: seconds of search (guided local search after path-cheapest-arc).
        fuzzy: soft lower bound s_i at theta1 (else a hard lower bound s_i).
        trace: if given, receives (seconds since the solve began, routes) for every solution
            the search finds.
        vehicles: with several centres or UAV types, one ``(depot row, Params of its type
            (one object per type: callbacks are shared by object), (n,) bool points it may
            serve)`` per UAV: each flies from its centre and back
            with its type's speed, battery, fixed cost, flight and inspection rates (the
            inspection cost C_h A of a point then depends on who serves it, so it joins the
            arcs into the point); None: ``p.fleet`` UAVs of ``p`` from node 0.

    Returns:
        (routes as node indices 1..n or None when no solution was found, wall seconds of the
        solve, OR-Tools' objective in yuan). With ``vehicles``, one route per UAV in their
        order, empty for a UAV left on the ground.
    """
    n = len(p.service)
    fleet = int(p.fleet) if vehicles is None else len(vehicles)
    kinds = [(0, p, None)] * fleet if vehicles is None else vehicles
    service = np.zeros(distances.shape[0])
    service[1:n + 1] = np.asarray(p.service, float)

    def matrices(q):
        """(transit, flight, arc) integer matrices of a UAV of parameters ``q``."""
        travel = distances / float(q.speed)
        arc = float(q.flight_per_m) * distances
        if vehicles is not None:
            arc = arc + float(q.hover_per_s) * service[None, :]
        return (np.ceil((travel + service[:, None]) * TIME_UNITS).astype(int),
                np.ceil(travel * TIME_UNITS).astype(int),
                np.rint(arc * ORTOOLS_COST_UNITS).astype(int))

    if vehicles is None:
        manager = pywrapcp.RoutingIndexManager(n + 1, fleet, 0)
    else:
        starts = [int(depot) for depot, _, _ in vehicles]
        manager = pywrapcp.RoutingIndexManager(distances.shape[0], fleet, starts, starts)
    routing = pywrapcp.RoutingModel(manager)
    node = manager.IndexToNode

    def callback(matrix):
        return routing.RegisterTransitCallback(lambda i, j: int(matrix[node(i), node(j)]))

    slowest = min(float(q.speed) for _, q, _ in kinds)  # the horizon of the slowest UAV
    horizon = _horizon(distances, p.replace(speed=np.asarray(slowest)))
    if vehicles is None:
        transit, flight, arc = matrices(p)
        routing.SetArcCostEvaluatorOfAllVehicles(callback(arc))
        routing.SetFixedCostOfAllVehicles(int(round(float(p.fixed) * ORTOOLS_COST_UNITS)))
        routing.AddDimension(callback(transit), horizon, horizon, False, "time")
        routing.AddDimension(callback(flight), 0, horizon, True, "flight")
    else:
        per_type = {}  # one set of callbacks per distinct Params of a type
        for _, q, _ in vehicles:
            if id(q) not in per_type:
                per_type[id(q)] = [callback(m) for m in matrices(q)]
        own = [per_type[id(q)] for _, q, _ in vehicles]
        for v, (_, q, _) in enumerate(vehicles):
            routing.SetArcCostEvaluatorOfVehicle(own[v][2], v)
            routing.SetFixedCostOfVehicle(int(round(float(q.fixed) * ORTOOLS_COST_UNITS)), v)
        routing.AddDimensionWithVehicleTransits([c[0] for c in own], horizon, horizon, False,
                                                "time")
        routing.AddDimensionWithVehicleTransits([c[1] for c in own], 0, horizon, True, "flight")
        for i in range(n):  # (this binding's SetAllowedVehiclesForIndex takes no list)
            barred = [v for v, (_, _, serves) in enumerate(vehicles) if not serves[i]]
            if barred:
                routing.VehicleVar(manager.NodeToIndex(i + 1)).RemoveValues(barred)
        for centre in set(range(n + 1, distances.shape[0])) - set(starts):  # no UAV there:
            routing.AddDisjunction([manager.NodeToIndex(centre)], 0)      # never a visit
    clock, flown = routing.GetDimensionOrDie("time"), routing.GetDimensionOrDie("flight")
    per_unit = ORTOOLS_COST_UNITS / TIME_UNITS
    for i in range(n):
        index = manager.NodeToIndex(i + 1)
        earliest = p.window_start[i] if not fuzzy else p.tolerance_start[i]
        clock.CumulVar(index).SetRange(_seconds(earliest), _seconds(p.tolerance_end[i]))
        if fuzzy:
            clock.SetCumulVarSoftLowerBound(index, _seconds(p.window_start[i]),
                                            int(round(float(p.early_per_s) * per_unit)))
        clock.SetCumulVarSoftUpperBound(index, _seconds(p.window_end[i]),
                                        int(round(float(p.late_per_s) * per_unit)))
    for v, (_, q, _) in enumerate(kinds):
        alpha, delta = float(q.cruise_limit), float(q.hover_limit)
        weight = int(math.ceil(BATTERY_UNITS * (delta / alpha - 1.0)))
        start, end = routing.Start(v), routing.End(v)
        clock.SlackVar(start).SetValue(0)
        span = clock.CumulVar(end) - clock.CumulVar(start)
        routing.solver().Add(BATTERY_UNITS * span + weight * flown.CumulVar(end)
                             <= int(BATTERY_UNITS * delta * TIME_UNITS))
        routing.AddVariableMaximizedByFinalizer(clock.CumulVar(start))
        routing.AddVariableMinimizedByFinalizer(clock.CumulVar(end))
    search = pywrapcp.DefaultRoutingSearchParameters()
    search.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    search.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH)
    search.time_limit.FromMilliseconds(int(time_limit * 1000))
    def routes_of(value):
        routes = []
        for v in range(fleet):
            index, route = value(routing.NextVar(routing.Start(v))), []
            while not routing.IsEnd(index):
                route.append(node(index))
                index = value(routing.NextVar(index))
            routes.append(route)
        return [r for r in routes if r] if vehicles is None else routes

    started = time.perf_counter()
    if trace is not None:
        routing.AddAtSolutionCallback(lambda: trace.append(
            (time.perf_counter() - started, routes_of(lambda var: var.Value()))))
    solution = routing.SolveWithParameters(search)
    wall = time.perf_counter() - started
    if solution is None:
        return None, wall, None
    return routes_of(solution.Value), wall, solution.ObjectiveValue() / ORTOOLS_COST_UNITS


def pyvrp_plan(distances: np.ndarray, p, positions: np.ndarray, time_limit: float
               ) -> tuple[list[list[int]] | None, float, float | None]:
    """Solve one instance with PyVRP (the model of the module docstring).

    Args:
        distances: (n + 1, n + 1) metres, node 0 the depot.
        p: a :class:`jaxga.Params`.
        positions: (n + 1, 3) metres; x and y name PyVRP's locations.
        time_limit: seconds of search (seed 0).

    Returns:
        (routes as node indices 1..n or None when no feasible solution was found, wall seconds
        of the solve, PyVRP's cost in yuan).
    """
    n, speed = len(p.service), float(p.speed)
    model = pyvrp.Model()
    where = [model.add_location(x=float(x), y=float(y)) for x, y, _ in positions]
    model.add_depot(where[0], tw_early=0, tw_late=_horizon(distances, p))
    for i in range(n):
        model.add_client(where[i + 1], service_duration=_seconds(p.service[i]),
                         tw_early=_seconds(p.window_start[i]), tw_late=_seconds(p.window_end[i]))
    model.add_vehicle_type(
        num_available=int(p.fleet), fixed_cost=int(round(float(p.fixed) * PYVRP_COST_UNITS)),
        unit_distance_cost=int(round(float(p.flight_per_m) * PYVRP_COST_UNITS
                                     / PYVRP_DISTANCE_UNITS)),
        shift_duration=int(min(float(p.cruise_limit), float(p.hover_limit)) * TIME_UNITS))
    for a in range(n + 1):
        for b in range(n + 1):
            if a != b:
                model.add_edge(where[a], where[b],
                               distance=int(round(distances[a, b] * PYVRP_DISTANCE_UNITS)),
                               duration=int(math.ceil(distances[a, b] / speed * TIME_UNITS)))
    started = time.perf_counter()
    result = model.solve(stop=MaxRuntime(time_limit), seed=0, display=False)
    wall = time.perf_counter() - started
    if not result.is_feasible():
        return None, wall, None
    routes = [[a.idx + 1 for a in route if a.is_client()] for route in result.best.routes()]
    return routes, wall, result.cost() / PYVRP_COST_UNITS


def scored(scenario, fm, params, routes: list[list[int]] | None) -> dict:
    """A plan (routes of node indices 1..n) scored by jaxga's oracle under each policy: cost,
    UAVs, distance, feasible, violations and the largest battery fraction; None entries when
    there is no plan."""
    if routes is None:
        return {policy: None for policy in POLICIES}
    ids = [[int(scenario.node_ids[i]) for i in route] for route in routes]
    out = {"routes": ["-".join(map(str, [0, *r, 0])) for r in ids]}
    for policy in POLICIES:
        plan = jaxga.evaluate(scenario, ids, params=params, policy=policy, flight_map=fm,
                              with_paths=False)
        out[policy] = {"cost": plan.cost, "uavs": plan.uavs, "distance": plan.distance,
                       "feasible": plan.feasible, "violations": len(plan.violations),
                       "battery": max(r.battery for r in plan.routes)}
    return out


def best_routes(result, first: int, count: int) -> list[list[int]]:
    """Routes (node indices 1..n) of the best of runs ``first .. first + count - 1`` of a
    Result (flat order): feasible first, then fewest violations, then lowest cost."""
    plans = result.plans[first:first + count]
    best = min(range(count), key=lambda i: (not plans[i].feasible, len(plans[i].violations),
                                            plans[i].cost))
    index_of = {int(pid): k for k, pid in enumerate(result.scenario.node_ids)}
    return [[index_of[pid] for pid in route.points[1:-1]] for route in plans[best].routes]


def instance_key(scenario, params) -> tuple:
    """What identifies an instance: the scenario and every parameter value."""
    return (scenario.name, tuple(v.tobytes() for v in params.arrays().values()))


def solved(name: str, scenario, fm, params, time_limit: float):
    """(routes, wall seconds, objective in yuan) of solver ``name`` on one instance."""
    if name == "pyvrp":
        return pyvrp_plan(fm.distances, params, scenario.node_positions, time_limit)
    return ortools_plan(fm.distances, params, time_limit, fuzzy=name == "ortools_fuzzy")


def peers(scenario, fm, params, time_limit: float, cache: dict, names: tuple[str, ...]) -> dict:
    """The plans of the solvers ``names`` on one instance, scored; each solved once per
    distinct instance (``cache`` maps :func:`instance_key` and the name to the record)."""
    records = {}
    for name in names:
        key = (instance_key(scenario, params), name)
        if key not in cache:
            routes, wall, objective = solved(name, scenario, fm, params, time_limit)
            cache[key] = {"wall_s": wall, "objective": objective,
                          **scored(scenario, fm, params, routes)}
            print(f"{scenario.name}: {name} {wall:.1f} s, objective {objective}", flush=True)
        records[name] = cache[key]
    return records


def jaxga_records(scenario, fm, settings, policy: str, split: str, descend: bool
                  ) -> list[dict]:
    """Per setting: jaxga's best of 10 seeds (all settings in one batched call), scored, with
    the call's GA run time shared out per setting."""
    result = jaxga.solve(scenario, seeds=SEEDS, overrides=settings, population=POPULATION,
                         generations=GENERATIONS, policy=policy, split=split, descend=descend,
                         variant="hybrid",
                         flight_map=fm)
    base = params_from_scenario(scenario)
    return [{"wall_s": result.run_s / len(settings), "compile_s": result.compile_s,
             "stages": result.stages,
             **scored(scenario, fm, with_overrides(base, s),
                      best_routes(result, k * SEEDS, SEEDS))}
            for k, s in enumerate(settings)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time-limit", type=float, default=10.0,
                        help="seconds per solve of each peer solver")
    args = parser.parse_args()
    study = sweep_settings({name: spec[1] for name, spec in PAPER_SWEEPS.items()})
    cache: dict = {}
    scenarios, sweep = [], []
    for name, settings in ((SWEEP_SCENARIO, study), ("factory20", [{}])):
        scenario = jaxga.load_scenario(name)
        fm = jaxga.flight_map(scenario)
        base = params_from_scenario(scenario)
        params = [with_overrides(base, s) for s in settings]
        alone = jaxga_records(scenario, fm, settings, "wait", "optimal", descend=False)
        own = next(k for k, p in enumerate(params)
                   if instance_key(scenario, p) == instance_key(scenario, base))
        plans = {"jaxga": alone[own],
                 "jaxga_descent": jaxga_records(scenario, fm, [{}], "wait", "optimal",
                                                descend=True)[0],
                 "jaxga_flexible": jaxga_records(scenario, fm, [{}], "flexible", "greedy",
                                                 descend=True)[0]}
        print(f"{name}: jaxga done", flush=True)
        scenarios.append({"scenario": name, "plans": {
            **plans, **peers(scenario, fm, base, args.time_limit, cache, SCENARIO_SOLVERS)}})
        if name == SWEEP_SCENARIO:
            sweep = [{"setting": s, "plans": {
                "jaxga": a, **peers(scenario, fm, p, args.time_limit, cache, SWEEP_SOLVERS)}}
                for s, a, p in zip(settings, alone, params)]
    path = write_result("solvers", {
        "time_limit_s": args.time_limit, "seeds": SEEDS, "population": POPULATION,
        "generations": GENERATIONS, "sweep_scenario": SWEEP_SCENARIO,
        "units": {"time_per_s": TIME_UNITS, "ortools_cost_per_yuan": ORTOOLS_COST_UNITS,
                  "pyvrp_distance_per_m": PYVRP_DISTANCE_UNITS,
                  "pyvrp_cost_per_yuan": PYVRP_COST_UNITS},
        "load_average": os.getloadavg(),
        "peer_versions": {"ortools": version("ortools"), "pyvrp": version("pyvrp")},
        "scenarios": scenarios, "settings": sweep,
    })
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
