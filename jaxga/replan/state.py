"""Where every UAV of a plan is at a given time, from the plan's own schedule (docs/replan.md,
"The state at the events").

A route's timeline is its flight from its origin (its centre, or where it was in flight) and
back, leg by leg, each point's wait and inspection in between. At time ``at``: an inspection
begun is done (one in progress finishes, and the UAV flies on from that point when it ends);
a UAV on a leg is where its path puts it at that moment; one waiting at a point is there,
the point still to inspect; a UAV not yet off the ground is free; a landed one has flown its
sortie. Its battery is what the timeline has used by then.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..plan import Plan, Route


@dataclasses.dataclass(frozen=True)
class UavAt:
    """One route's UAV at the time of the events.

    Attributes:
        route: the route's number in the plan (from 1).
        label: how plans name it (``UAV 2``, or its label when it began in flight).
        centre: its centre's id; uav_type: its type's name.
        status: ``ground`` (not off yet: free), ``flying`` or ``landed`` (its sortie flown).
        position: where it is, metres (d,), when flying; else None.
        ready: seconds, when it may fly on (the end of an inspection in progress, else the
            time of the events).
        battery_used: the share of its battery used by ``ready``.
        done: ids of its points inspected, or begun, by then.
        left: ids of its points still to inspect, in its plan's order.
        between: the node ids of the leg it flies at that moment (None: at a point; 0 is a
            centre, or the position of a UAV that was in flight when the plan began).
        out_of_service: it serves no point any more (it was so when the plan began).
        flown: the waypoints it has flown in the plan by then, metres (k, d); None on the
            ground (or not yet flying on).
    """

    route: int
    label: str
    centre: str
    uav_type: str
    status: str
    position: np.ndarray | None
    ready: float
    battery_used: float
    done: tuple[int, ...]
    left: tuple[int, ...]
    between: tuple[int, int] | None = None
    out_of_service: bool = False
    flown: np.ndarray | None = None


@dataclasses.dataclass(frozen=True)
class _Phase:
    """A stretch of a route's timeline: flying the leg ``nodes`` (matrix rows), or hovering
    at ``nodes[1]`` (waiting or inspecting)."""

    begin: float
    end: float
    flying: bool
    nodes: tuple[int, int]
    visit: int | None = None  # the index of the visit it inspects, when inspecting


def fleet_at(plan: Plan, scenario, flight_map, at: float, params) -> list[UavAt]:
    """Every route's UAV of ``plan`` (a plan of ``scenario``, flown on ``flight_map`` with
    ``params``, :func:`jaxga.params.params_from_scenario`) at ``at`` seconds."""
    from ..fleets import route_vehicles  # (it builds on the evaluator)

    index_of = {int(pid): k + 1 for k, pid in enumerate(scenario.ids)}
    flown = route_vehicles(scenario, params, [r.vehicle for r in plan.routes], len(plan.routes))
    labels = route_labels([v.label for v in flown])
    idle = {u.label for u in scenario.in_flight if u.out_of_service}
    out = []
    for k, (route, vehicle) in enumerate(zip(plan.routes, flown)):
        origin = vehicle.depot if vehicle.start.origin is None else vehicle.start.origin
        nodes = [origin] + [index_of[v.point] for v in route.schedule] + [vehicle.depot]
        common = dict(route=k + 1, label=labels[k], centre=vehicle.centre,
                      uav_type=vehicle.uav_type, out_of_service=vehicle.label in idle)
        out.append(_uav_at(common, route, vehicle, nodes, flight_map, at, scenario))
    return out


def route_labels(given: list[str | None]) -> list[str]:
    """Each route's UAV label: its own when it began in flight, else ``UAV k`` for its
    route number k, or the next number no other route's label holds."""
    taken, out = {g for g in given if g is not None}, []
    for k, label in enumerate(given):
        number = k + 1
        while label is None and f"UAV {number}" in taken:
            number += 1
        out.append(label or f"UAV {number}")
        taken.add(out[-1])
    return out


def _timeline(route: Route, nodes: list[int], ready: float) -> list[_Phase]:
    """The phases of a route flown from ``nodes[0]`` (hovering from ``ready`` to its
    departure when it was in flight) through its visits to ``nodes[-1]``."""
    phases = [_Phase(ready, route.depart, False, (nodes[0], nodes[0]))]
    clock = route.depart
    for k, visit in enumerate(route.schedule):
        a, b = nodes[k], nodes[k + 1]
        phases += [_Phase(clock, visit.arrival, True, (a, b)),
                   _Phase(visit.arrival, visit.start, False, (b, b)),
                   _Phase(visit.start, visit.end, False, (b, b), visit=k)]
        clock = visit.end
    phases.append(_Phase(clock, route.return_, True, (nodes[-2], nodes[-1])))
    return phases


def _uav_at(common: dict, route: Route, vehicle, nodes: list[int], flight_map, at: float,
            scenario) -> UavAt:
    """The UAV of ``route`` (its :class:`UavAt` fields ``common``) at ``at``; ``nodes`` its
    route's matrix rows, from its origin to its centre."""
    p = vehicle.params.arrays()
    airborne = vehicle.start.airborne
    ready = vehicle.start.ready if airborne else route.depart
    ids = [v.point for v in route.schedule]
    positions = scenario.node_positions
    if airborne and at <= ready:  # still as the plan began: where it was, not yet free
        return UavAt(**common, status="flying", position=positions[nodes[0]].copy(),
                     ready=ready, battery_used=vehicle.start.used, done=(), left=tuple(ids))
    if at <= route.depart and not airborne:
        return UavAt(**common, status="ground", position=None, ready=at, battery_used=0.0,
                     done=(), left=tuple(ids))
    phases = _timeline(route, nodes, ready)
    flown = _flown(phases, at, flight_map)
    if at >= route.return_:
        return UavAt(**common, status="landed", position=None, ready=route.return_,
                     battery_used=route.battery, done=tuple(ids), left=(), flown=flown)
    used = vehicle.start.used
    for phase in phases:
        begun = phase.visit is not None and phase.begin <= at  # an inspection finishes
        until = phase.end if begun else min(at, phase.end)
        used += max(until - phase.begin, 0.0) / float(
            p["cruise_limit" if phase.flying else "hover_limit"])
        if phase.end > at:  # the phase it is in at that moment
            break
    done = tuple(v.point for v in route.schedule if v.start <= at)
    left = tuple(ids[len(done):])
    if phase.flying:
        between = tuple(int(scenario.node_ids[n]) for n in phase.nodes)
        return UavAt(**common, status="flying", position=flown[-1].copy(), ready=at,
                     battery_used=used, done=done, left=left, between=between, flown=flown)
    return UavAt(**common, status="flying", position=positions[phase.nodes[1]].copy(),
                 ready=phase.end if phase.visit is not None else at,
                 battery_used=used, done=done, left=left, flown=flown)


def _flown(phases: list[_Phase], at: float, flight_map) -> np.ndarray:
    """The waypoints of the legs flown by ``at`` (the leg it is on, up to where it is)."""
    parts = [flight_map.path(phases[0].nodes[0], phases[0].nodes[0])]
    for phase in phases:
        if phase.flying and phase.begin < at:
            share = min((at - phase.begin) / (phase.end - phase.begin), 1.0)
            parts.append(_prefix(flight_map.path(*phase.nodes), share)[1:])
    return np.vstack(parts)


def _prefix(waypoints: np.ndarray, share: float) -> np.ndarray:
    """The polyline ``waypoints`` (k, d) up to the point ``share`` (0..1) of its length, that
    point last."""
    steps = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    if len(steps) == 0 or steps.sum() == 0:
        return waypoints[:1].copy()
    target = share * steps.sum()
    reached = np.concatenate([[0.0], np.cumsum(steps)])
    k = min(int(np.searchsorted(reached, target, side="right")) - 1, len(steps) - 1)
    part = (target - reached[k]) / steps[k] if steps[k] > 0 else 0.0
    return np.vstack([waypoints[:k + 1], waypoints[k] + part * (waypoints[k + 1] - waypoints[k])])
