"""The NumPy reference evaluator: the oracle every faster path is tested against (docs/model.md).

Given distances, parameters and a route set, it computes in float64 the full schedule, the
cost split of formula (4) and every violated constraint. It is written for clarity, one route
and one point at a time.

Timing policies (``r`` is the UAV's ready time: 0, the scenario's start, or a UAV in
flight's; docs/model.md):
    ``wait``: the UAV takes off at ``max(r, s_i1 - t_0,i1)``, so that it reaches its first
        point as that point's agreed window opens; it starts each inspection at
        ``max(arrival, s_i)`` and hovers while it waits.
    ``no_wait``: every inspection starts on arrival; the take-off time ``t >= r`` is chosen to
        minimise first the seconds outside tolerance windows, then the window penalty, then
        the take-off time itself (the earliest optimal schedule); a UAV in flight flies on
        at ``r``.
    ``flexible``: the start times are chosen freely, ``b_i >= arrival`` and inside the
        tolerance windows, to minimise the route's total window penalty: starting a point early
        (at theta1 per second) to be on time further on can pay. The earliest optimal schedule
        is reported. When no schedule fits every tolerance window, the route is infeasible and
        is scheduled as under ``wait``. The battery is checked for the chosen schedule.

Window penalty of a start ``b`` (formula 5): ``theta1 (s - b)`` before the agreed window,
``theta2 (b - e)`` after it, zero inside. A start outside the tolerance window ``[S, E]`` is a
violation; its penalty is still counted by the same two lines, so that the cost of an
infeasible plan stays meaningful.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

from .distances import flight_map as scenario_flight_map
from .errors import RouteError
from .params import Params, params_from_scenario
from .penalty import horizon, violation_weight
from .fleets import Start, Vehicle, fleet_names, route_vehicles, station_violations
from .plan import Plan, Route, Violation, Visit, strip_depot

# Slack for comparing seconds: schedules are sums of a few dozen float64 terms.
TIME_EPS = 1e-9


def window_penalty(start, s, e, early_per_s, late_per_s):
    """Formula (5), extended linearly outside the tolerance window: yuan, same shape as start."""
    return early_per_s * np.maximum(s - start, 0.0) + late_per_s * np.maximum(start - e, 0.0)


def tolerance_excess(start, S, E):
    """Seconds by which ``start`` lies outside the tolerance window ``[S, E]`` (0 inside)."""
    return np.maximum(S - start, 0.0) + np.maximum(start - E, 0.0)


def _no_wait_departure(offsets, s, e, S, E, early_per_s, late_per_s, ready=0.0) -> float:
    """Optimal take-off time under ``no_wait``: starts are ``t + offsets``.

    Both criteria are convex and piecewise linear in ``t`` with kinks where a start meets a
    window bound, so the optimum over ``t >= ready`` lies at ``ready`` or at one of those
    kinks.
    """
    kinks = np.concatenate([S - offsets, s - offsets, e - offsets, E - offsets, [ready]])
    candidates = np.unique(np.maximum(kinks, ready))
    starts = candidates[:, None] + offsets[None, :]
    excess = tolerance_excess(starts, S, E).sum(axis=1)
    penalty = window_penalty(starts, s, e, early_per_s, late_per_s).sum(axis=1)
    best = excess <= excess.min() + TIME_EPS
    best &= penalty <= penalty[best].min() + TIME_EPS
    return float(candidates[np.argmax(best)])


def _flexible_starts(offsets, s, e, S, E, early_per_s, late_per_s, ready=0.0
                     ) -> np.ndarray | None:
    """Earliest penalty-optimal start times under ``flexible``, or None when none fits the
    tolerance windows.

    With ``offsets`` the no-wait arrival times after a take-off at 0, write each start as
    ``b_k = offsets_k + c_k``: the constraints become ``ready <= c_1 <= ... <= c_m`` (no
    take-off before ``ready``; a start may wait, never precede its arrival) and the problem
    is isotonic regression with convex piecewise-linear losses. Its componentwise-earliest
    optimum takes values among the kinks ``bound - offset_k`` of the losses and ``ready``,
    so a dynamic program over those candidates, with prefix minima, is exact.
    """
    lower = np.maximum.accumulate(np.maximum(S - offsets, ready))
    if np.any(lower > E - offsets + TIME_EPS):
        return None
    kinks = np.concatenate([S - offsets, s - offsets, e - offsets, E - offsets, [ready]])
    grid = np.unique(kinks[kinks >= ready])
    starts = grid[None, :] + offsets[:, None]
    inside = (starts >= S[:, None] - TIME_EPS) & (starts <= E[:, None] + TIME_EPS)
    loss = np.where(inside, window_penalty(starts, s[:, None], e[:, None], early_per_s,
                                           late_per_s), np.inf)
    values = [loss[0]]
    for k in range(1, len(offsets)):
        values.append(loss[k] + np.minimum.accumulate(values[-1]))
    c = np.empty(len(offsets))
    limit = len(grid)
    for k in range(len(offsets) - 1, -1, -1):
        v = values[k][:limit]
        best = v.min()
        c[k] = grid[np.argmax(v <= best + TIME_EPS * max(1.0, abs(best)))]
        limit = int(np.searchsorted(grid, c[k], side="right"))
    return offsets + c


def schedule_route(nodes: Sequence[int], distances: np.ndarray, params: Params, policy: str,
                   ids: np.ndarray, depot: int = 0, state: Start = Start()
                   ) -> tuple[Route, list[Violation]]:
    """Schedule one sortie.

    Args:
        nodes: matrix indices of the points in visiting order (1..n; the depot is implicit).
        distances: (N, N) metres, N = n + 1 (more with several centres).
        params: float parameters (:class:`Params`) of the UAV flying it.
        policy: ``"wait"``, ``"no_wait"`` or ``"flexible"``.
        ids: (N,) node ids, for the report.
        depot: the matrix row of the centre it returns to (and takes off from).
        state: where and when it begins (:class:`jaxga.fleets.Start`): from its origin (the
            depot by default), never before ``ready``; a UAV in flight hovers from ``ready``
            until it flies on, and that hover counts with the battery it has used.

    Returns:
        The route and its violations (``route`` left unset on them).
    """
    p = params.arrays()
    pts = np.asarray(nodes, dtype=int) - 1
    origin = depot if state.origin is None else state.origin
    stops = np.concatenate([[origin], np.asarray(nodes, dtype=int), [depot]])
    legs = distances[stops[:-1], stops[1:]]
    travel = legs / p["speed"]
    s, e = p["window_start"][pts], p["window_end"][pts]
    S, E = p["tolerance_start"][pts], p["tolerance_end"][pts]
    service = p["service"][pts]

    offsets = np.cumsum(travel[:-1]) + np.concatenate([[0.0], np.cumsum(service[:-1])])
    planned = None
    if policy == "flexible" and len(pts):
        planned = _flexible_starts(offsets, s, e, S, E, p["early_per_s"], p["late_per_s"],
                                   state.ready)
    if not len(pts):  # a UAV in flight with nothing left to inspect: it flies home
        depart = state.ready
    elif planned is not None:
        depart = float(planned[0] - travel[0])
    elif policy in ("wait", "flexible"):
        depart = max(state.ready, float(s[0] - travel[0]))
    elif policy == "no_wait":  # a UAV in flight flies on at once
        depart = state.ready if state.airborne else _no_wait_departure(
            offsets, s, e, S, E, p["early_per_s"], p["late_per_s"], state.ready)
    else:
        raise RouteError(f"policy: must be one of 'wait', 'no_wait', 'flexible' (got {policy!r})")

    visits, violations = [], []
    clock = depart
    for k in range(len(pts)):
        arrival = clock + travel[k]
        if planned is not None:
            start = max(arrival, float(planned[k]))
        elif policy in ("wait", "flexible"):
            start = max(arrival, s[k])
        else:
            start = arrival
        end = start + service[k]
        penalty = float(window_penalty(start, s[k], e[k], p["early_per_s"], p["late_per_s"]))
        point = int(ids[nodes[k]])
        visits.append(Visit(point=point, arrival=float(arrival), start=float(start),
                            wait=float(start - arrival), end=float(end),
                            early=float(max(s[k] - start, 0.0)), late=float(max(start - e[k], 0.0)),
                            penalty=penalty, window=(float(s[k]), float(e[k])),
                            tolerance=(float(S[k]), float(E[k]))))
        if start < S[k] - TIME_EPS:
            violations.append(Violation("early", float(S[k] - start), point=point))
        if start > E[k] + TIME_EPS:
            violations.append(Violation("late", float(start - E[k]), point=point))
        clock = end
    returned = clock + travel[-1]
    distance = float(legs.sum())
    flight_s = distance / float(p["speed"])
    hovered = depart - state.ready if state.airborne else 0.0  # before it flies on
    hover_s = float(service.sum() + sum(v.wait for v in visits) + hovered)
    battery = (state.used + flight_s / float(p["cruise_limit"])
               + hover_s / float(p["hover_limit"]))
    if battery > 1.0 + TIME_EPS:
        violations.append(Violation("battery", battery - 1.0))
    load = float(p["load"][pts].sum())
    if load > float(p["capacity"]) * (1.0 + TIME_EPS):
        violations.append(Violation("capacity", load / float(p["capacity"]) - 1.0))
    route = Route(points=(0, *[v.point for v in visits], 0), distance=distance, flight_s=flight_s,
                  hover_s=hover_s, battery=battery, depart=depart, return_=float(returned),
                  schedule=tuple(visits), load=load)
    return route, violations


def evaluate_indices(distances: np.ndarray, params: Params, routes: Sequence[Sequence[int]], *,
                     policy: str, ids: np.ndarray, flight_map=None,
                     vehicles: Sequence[Vehicle] | None = None) -> Plan:
    """Evaluate routes given as matrix indices (1..n) of the points.

    Args:
        distances: (N, N) metres, N = n + 1 (more with several centres).
        params: float parameters.
        routes: each route's point indices in visiting order; empty routes are dropped.
        policy: ``"wait"``, ``"no_wait"`` or ``"flexible"``.
        ids: (N,) node ids (0 first).
        flight_map: when given, each route carries its waypoints.
        vehicles: what flies each route (one per route, empty ones included); default every
            route from row 0 with ``params``. At most ``params.fleet`` routes in all; the
            counts per centre and type are for the caller to check (:func:`evaluate` does).
    """
    p = params.arrays()
    fleet = vehicles or [Vehicle(0, params)] * len(routes)
    built, violations, flown = [], [], []
    flying = ((r, v) for r, v in zip(routes, fleet, strict=True) if len(r) or v.start.airborne)
    for nodes, vehicle in flying:
        route, broken = schedule_route(nodes, distances, vehicle.params, policy, ids,
                                       vehicle.depot, vehicle.start)
        route = dataclasses.replace(route, centre=vehicle.centre, uav_type=vehicle.uav_type,
                                    uav=vehicle.label)
        if flight_map is not None:
            origin = vehicle.depot if vehicle.start.origin is None else vehicle.start.origin
            route = dataclasses.replace(route, path=flight_map.route_path(
                [origin, *nodes, vehicle.depot]))
        violations += [_on_route(v, len(built)) for v in broken]
        built.append(route)
        flown.append((nodes, vehicle))

    counts = Counter(i for r in routes for i in r)
    for index in range(1, len(p["service"]) + 1):  # the points (rows past them: centres)
        if counts[index] == 0:
            violations.append(Violation("unvisited", 1.0, point=int(ids[index])))
        elif counts[index] > 1:
            violations.append(Violation("repeated", float(counts[index] - 1), point=int(ids[index])))
    if len(built) > p["fleet"]:
        violations.append(Violation("fleet", float(len(built) - p["fleet"])))

    fixed = flight = hover = 0.0
    for name in dict.fromkeys(v.uav_type for _, v in flown):  # each type's rates, in order
        group = [(nodes, v, r) for (nodes, v), r in zip(flown, built) if v.uav_type == name]
        rates = {k: np.asarray(group[0][1].params[k], dtype=np.float64)
                 for k in ("fixed", "flight_per_m", "hover_per_s")}
        served = sum(p["service"][np.asarray(nodes, dtype=int) - 1].sum() for nodes, _, _ in group)
        launched = sum(not v.start.airborne for _, v, _ in group)  # in flight: already spent
        fixed += float(rates["fixed"] * launched)
        flight += float(rates["flight_per_m"] * sum(r.distance for _, _, r in group))
        hover += float(rates["hover_per_s"] * served)
    costs = {
        "fixed": fixed,
        "flight": flight,
        "hover": hover,
        "penalty": float(sum(v.penalty for r in built for v in r.schedule)),
    }
    return Plan(routes=tuple(built), costs=costs, violations=tuple(violations), policy=policy)


def penalised_cost(plan: Plan, distances: np.ndarray, params: Params) -> float:
    """The GA's fitness of a plan (lower is better): its cost plus the infeasibility penalty of
    :mod:`jaxga.penalty` for each violation and its size."""
    p = params.replace(**params.arrays())
    scale = float(horizon(np, p))
    size = sum(v.amount / scale if v.kind in ("early", "late") else v.amount
               for v in plan.violations)
    return plan.cost + float(violation_weight(np, distances, p)) * (len(plan.violations) + size)


def evaluate(scenario, routes: Sequence[Sequence[int]], *, params: Params | None = None,
             policy: str | None = None, flight_map=None, with_paths: bool = True,
             vehicles: Sequence[tuple[str | None, str | None]] | None = None) -> Plan:
    """Evaluate a route set of a scenario, routes given by point id.

    Args:
        scenario: a :class:`jaxga.Scenario`.
        routes: point ids in visiting order, one sequence per UAV; depot ids (0) at the ends
            are allowed and ignored.
        params: parameters (default: the scenario's own).
        policy: timing policy (default: the scenario's).
        flight_map: a precomputed :class:`jaxga.distances.FlightMap` (default: computed or cached).
        with_paths: attach the waypoints to each route.
        vehicles: per route, the id of its centre and the name of its UAV type (a plan
            document's ``centre`` and ``type``; :func:`jaxga.plan.vehicles_from_plan`), and
            third the label of a UAV in flight that flies it; None, or None in a pair, for
            the scenario's only centre or type. With several centres or types, each route
            must name its own. None with UAVs in flight: the routes get the UAVs of least
            total cost (:func:`assign_uavs`).

    Raises:
        RouteError: a route names an unknown id, centre or type, passes the depot in its
            middle, or names no centre or type where the scenario has several.

    Examples:
        >>> from jaxga import load_scenario
        >>> plan = evaluate(load_scenario("factory20-open"),
        ...                 [[2, 16, 6, 3, 4, 13], [14, 5, 11, 19, 7, 18, 8, 10, 17], [15, 12, 9, 20, 1]])
        >>> round(plan.distance, 1), plan.uavs, plan.feasible
        (750.1, 3, True)
    """
    index_of = {int(pid): k + 1 for k, pid in enumerate(scenario.ids)}
    indices = []
    for r, route in enumerate(routes):
        nodes = strip_depot(route, r + 1)
        for pid in nodes:
            if pid not in index_of:
                raise RouteError(
                    f"routes: route {r + 1} names point {pid!r}, which the scenario "
                    f"{scenario.name!r} does not have"
                )
        indices.append([index_of[pid] for pid in nodes])
    fm = flight_map if flight_map is not None else scenario_flight_map(scenario)
    return evaluate_routes(scenario, fm.distances,
                           params if params is not None else params_from_scenario(scenario),
                           indices, policy=policy or scenario.policy,
                           flight_map=fm if with_paths else None,
                           vehicles=vehicles or (None if scenario.in_flight  # assigned
                                                 else [(None, None)] * len(indices)))


def evaluate_routes(scenario, distances: np.ndarray, params: Params,
                    routes: Sequence[Sequence[int]], *, policy: str, flight_map=None,
                    vehicles: Sequence[tuple[str | None, str | None]] | None = None) -> Plan:
    """Evaluate routes (matrix indices 1..n) of ``scenario``, each flown by the UAV its
    (centre, type) pair names (see :func:`evaluate`), or where none are given (an engine's
    routes) and the scenario names centres or types, by the UAV :func:`assign_uavs` gives it.

    Args:
        distances: the scenario's (N, N) metres.
        params: the run's parameters.
        routes: each route's point indices in visiting order.
        policy: timing policy.
        flight_map: when given, each route carries its waypoints.
        vehicles: one (centre, type) pair per route, empty routes included.
    """
    if not scenario.mixed:
        fleet = None if vehicles is None else route_vehicles(scenario, params, vehicles,
                                                             len(routes))
        return evaluate_indices(distances, params, routes, policy=policy,
                                ids=scenario.node_ids, flight_map=flight_map,
                                vehicles=fleet if scenario.named else None)
    if vehicles is None:
        routes = [r for r in routes if len(r)]
        vehicles = assign_uavs(scenario, distances, params, routes, policy)
    named = {v[2] for v in vehicles if len(v) > 2}
    homing = [v for v in fleet_names(scenario)
              if len(v) > 2 and v[2] not in named]  # in flight, given no route
    routes, vehicles = list(routes) + [[]] * len(homing), list(vehicles) + homing
    fleet = route_vehicles(scenario, params, vehicles, len(routes))
    plan = evaluate_indices(distances, params, routes, policy=policy, ids=scenario.node_ids,
                            flight_map=flight_map, vehicles=fleet)
    flown = [v for nodes, v in zip(routes, fleet) if len(nodes) or v.start.airborne]
    plan = dataclasses.replace(plan, violations=plan.violations
                               + tuple(station_violations(scenario, flown, plan.routes)))
    if scenario.named:
        return plan
    return dataclasses.replace(plan, routes=tuple(  # the one centre and type go unnamed
        dataclasses.replace(r, centre=None, uav_type=None) for r in plan.routes))


def assign_uavs(scenario, distances: np.ndarray, params: Params,
                routes: Sequence[Sequence[int]], policy: str) -> list[tuple[str, str]]:
    """The (centre id, type name) of each non-empty route (with the label of a UAV in flight,
    :func:`jaxga.fleets.row_vehicle`): the assignment of routes to the
    fleet's UAVs (:func:`jaxga.fleets.fleet_uavs`) of least total penalised cost, each route
    priced alone as each UAV flies it (``scipy.optimize.linear_sum_assignment``, exact); a
    route beyond the fleet's size gets the first UAV on the ground (a ``stationed``
    violation)."""
    names = fleet_names(scenario)
    kinds = sorted(set(names), key=names.index)
    priced = {}

    def alone(nodes, vehicle):
        plan = evaluate_indices(distances, params, [nodes], policy=policy,
                                ids=scenario.node_ids, vehicles=vehicle)
        broken = [v for v in plan.violations if v.kind != "unvisited"]
        broken += station_violations(scenario, vehicle, plan.routes)
        return penalised_cost(dataclasses.replace(plan, violations=tuple(broken)), distances,
                              params)

    for kind in kinds:  # one pricing per kind of UAV, shared by the UAVs of that kind
        vehicle = route_vehicles(scenario, params, [kind], 1)
        # a UAV in flight flies home anyway: a route costs it what it adds to that
        idle = alone([], vehicle) if vehicle[0].start.airborne else 0.0
        for i, nodes in enumerate(routes):
            priced[i, kind] = alone(nodes, vehicle) - idle
    cost = np.array([[priced[i, kind] for kind in names] for i in range(len(routes))])
    chosen = [next((v for v in names if len(v) == 2), names[0])] * len(routes)  # on the ground
    for i, u in zip(*linear_sum_assignment(cost)):
        chosen[i] = names[u]
    return chosen


def _on_route(violation: Violation, route: int) -> Violation:
    return Violation(violation.kind, violation.amount, point=violation.point, route=route)

