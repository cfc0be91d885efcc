"""What is left of a plan after the events: the scenario of the rest of the day, and the
current plan continued in it (docs/replan.md, "What is left").

The residual scenario starts at the events' time (``[timing] start``): its points are those
not yet inspected, less the removed ones and those inside new obstacles, with the changes
and the new points; its map has the new obstacles; its fleet is what has not landed nor
gone out of service on the ground, the UAVs in the air as ``[[fleet.in_flight]]`` entries
from where they are (out of service ones serve nothing and fly home); the new speeds are
its types' speeds. A UAV caught inside a new no-fly zone first leaves it by the shortest way
out: straight to the centre of the nearest free cell, its time and battery spent on that.
"""

from __future__ import annotations

import copy
import dataclasses
import re
from collections import Counter
from typing import Any

import numpy as np
from scipy import ndimage

from ..distances import FlightMap, flight_map
from ..errors import ScenarioError
from ..evaluate import evaluate, penalised_cost
from ..fleets import fleet_names
from ..grid import cell_of, obstacle_table, occupancy
from ..params import params_from_scenario
from ..remap import updated_flight_map
from ..scenario import Scenario
from ..scenario_io import scenario_from_document
from ..validate import DocumentChecks, check_windows
from .events import Events
from .state import UavAt


@dataclasses.dataclass(frozen=True)
class Residual:
    """The rest of the day after the events.

    Attributes:
        scenario: the residual scenario (see the module docstring).
        fleet: every route's UAV of the plan at the events' time.
        continuation: the current plan continued: per UAV of the residual fleet that has
            points left, ``((centre, type[, label]), point ids)``, the new points inserted
            where they cost least.
        notes: what a person should know (points no UAV can serve any more, UAVs leaving a
            no-fly zone, UAVs out of service).
        flight_map: the residual scenario's distances and paths.
    """

    scenario: Scenario
    fleet: tuple[UavAt, ...]
    continuation: tuple[tuple[tuple[str, ...], tuple[int, ...]], ...]
    notes: tuple[str, ...]
    flight_map: FlightMap


def residual(scenario: Scenario, fleet: list[UavAt], events: Events, previous: FlightMap,
             *, use_cache: bool = True) -> Residual:
    """The residual scenario and continuation of a plan of ``scenario`` (its distances
    ``previous``) whose UAVs are ``fleet`` (:func:`jaxga.replan.state.fleet_at`) when
    ``events`` happen; the residual distances from the on-disk cache unless ``use_cache``
    is False, else from ``previous`` where the new obstacles leave its paths
    (:func:`jaxga.remap.updated_flight_map`).

    Raises:
        ScenarioError: an event names a route, point or type the plan does not have, or the
            residual scenario is not valid (named as the events at their time).
    """
    source = f"events at {events.at:g} s"
    _check_names(scenario, fleet, events, source)
    notes: list[str] = []
    document = scenario.to_document()
    document["name"] = f"{re.sub(r'-at-[0-9.e+]+$', '', scenario.name)}-at-{events.at:g}"
    if events.obstacles:
        if scenario.grid is None:
            raise ScenarioError(f"{source}: obstacles: the scenario has no grid to place them")
        document["grid"]["obstacles"] = (document["grid"].get("obstacles", [])
                                         + [obstacle_table(ob) for ob in events.obstacles])
    residual_grid = (None if scenario.grid is None else
                     dataclasses.replace(scenario.grid, obstacles=scenario.grid.obstacles
                                         + events.obstacles))
    blocked = None if residual_grid is None else occupancy(residual_grid)

    done = {p for u in fleet for p in u.done}
    points = []
    for p in document["points"] + [copy.deepcopy(p) for p in events.points]:
        pid = p["id"]
        if pid in done or pid in events.remove:
            continue
        p = {**p, **events.changes.get(pid, {})}
        if blocked is not None and _inside(residual_grid, blocked, p["position"]):
            notes.append(f"point {pid} lies inside a new obstacle: no UAV can serve it")
            continue
        points.append(p)
    if not points:
        raise ScenarioError(f"{source}: nothing to re-plan: every point is inspected, begun "
                            "or removed by then (the UAVs in the air fly home as planned)")
    document["points"] = points
    kept = {p["id"] for p in points}
    every = set(scenario.ids.tolist()) | {p["id"] for p in events.points}
    document["timing"]["retired"] = sorted(set(scenario.retired) | (every - kept))

    document["timing"]["start"] = events.at
    _set_speeds(document, events)
    flying, gone = [], []
    for u in fleet:
        out = _out(u, events)
        if u.status == "landed" or (out and u.status == "ground"):
            gone.append(u)
            notes.append(f"{u.label} is {'landed' if u.status == 'landed' else 'out of service'}"
                         " and flies no more")
            continue
        if u.status == "flying":
            entry = _in_flight(u, out, residual_grid, blocked, *_flight_numbers(document, u),
                               notes)
            flying.append(entry)
            if out:
                notes.append(f"{u.label} is out of service: it flies home from "
                             f"{_where(entry['position'])}")
    _remove_uavs(document, gone, source)
    document["fleet"]["in_flight"] = flying
    try:
        left = scenario_from_document(document, source=source)
    except ScenarioError as exc:
        raise ScenarioError(f"{exc} (in the scenario left after the events)") from None
    continuation = [((u.centre, u.uav_type) + ((u.label,) if u.status == "flying" else ()),
                     tuple(p for p in u.left if p in kept))
                    for u in fleet if u not in gone and not _out(u, events)]
    new_points = [p["id"] for p in points if p["id"] not in {q for _, r in continuation
                                                              for q in r}]
    fm = flight_map(left, use_cache=use_cache, compute=lambda: None if left.grid is None else
                    updated_flight_map(previous, left.grid, left.node_positions,
                                       left.node_labels))
    return Residual(left, tuple(fleet), _inserted(left, fm, continuation, new_points),
                    tuple(notes), fm)


def _out(u: UavAt, events: Events) -> bool:
    """Whether ``u`` serves no point after the events (it was, or now goes, out of service)."""
    return u.out_of_service or u.route in events.out_of_service


def _check_names(scenario: Scenario, fleet: list[UavAt], events: Events, source: str) -> None:
    """The events fit the plan: after its start; the routes, points and types they name
    exist; each change keeps its point's window inside its tolerance."""
    if events.at < scenario.start:
        raise ScenarioError(f"{source}: at: the plan begins at {scenario.start:g} s "
                            f"(got {events.at:g})")
    routes = len(fleet)
    for k, r in enumerate(events.out_of_service):
        if r > routes:
            raise ScenarioError(f"{source}: out_of_service[{k}]: the plan has {routes} route(s)"
                                f" (got {r})")
    ids = set(scenario.ids.tolist())
    new = [int(p["id"]) for p in events.points]
    for k, pid in enumerate(new):
        if pid in ids or pid in new[:k]:
            raise ScenarioError(f"{source}: points[{k}].id: id {pid} is taken")
        if pid in scenario.retired:
            raise ScenarioError(f"{source}: points[{k}].id: id {pid} is taken by a point an "
                                "earlier plan of the day inspected or dropped")
    done = {p for u in fleet for p in u.done}
    for field, named in (("remove", events.remove), ("changes", tuple(events.changes))):
        for k, pid in enumerate(named):
            if pid not in ids and pid not in new:
                raise ScenarioError(f"{source}: {field}[{k}]: no point has id {pid}")
            if pid in done:
                raise ScenarioError(f"{source}: {field}[{k}]: point {pid} is inspected (or "
                                    f"begun) by {events.at:g} s")
    _check_changes(scenario, events, source)
    for name in events.speeds:
        if name not in scenario.type_names:
            raise ScenarioError(f"{source}: speed.{name}: the fleet has no such UAV type "
                                f"({', '.join(scenario.type_names)})")


def _check_changes(scenario: Scenario, events: Events, source: str) -> None:
    """Each ``[[changes]]`` entry's values, and its point's window inside its tolerance."""
    check = DocumentChecks(source)
    current = {int(i): (w.tolist(), t.tolist()) for i, w, t in
               zip(scenario.ids, scenario.windows, scenario.tolerances)}
    for k, (pid, change) in enumerate(events.changes.items()):
        if pid not in current:  # a new point's: checked with the rest of the day's scenario
            continue
        field = f"changes[{k}] (id {pid})"
        window, tolerance = current[pid]
        if "window" in change:
            window = check.vector(change["window"], f"{field}.window", 2, minimum=0.0)
        if "tolerance" in change:
            tolerance = check.vector(change["tolerance"], f"{field}.tolerance", 2, minimum=0.0)
        if "service" in change:
            check.number(change["service"], f"{field}.service", minimum=0.0)
        check_windows(source, field, window, tolerance)


def _set_speeds(document: dict[str, Any], events: Events) -> None:
    """The residual document's speeds: every UAV's, or each type's, as the events set them."""
    fleet = document["fleet"]
    if "types" not in fleet:
        fleet["speed"] = events.speed or events.speeds.get("default", fleet["speed"])
        return
    for t in fleet["types"]:
        t["speed"] = events.speed or events.speeds.get(t["name"], t["speed"])


def _flight_numbers(document: dict[str, Any], u: UavAt) -> tuple[float, float]:
    """The cruise speed (m/s) and cruise limit (s) of ``u``'s type in the residual
    ``document``."""
    fleet = document["fleet"]
    t = fleet if "types" not in fleet else next(t for t in fleet["types"]
                                                if t["name"] == u.uav_type)
    return t["speed"], t["cruise_limit"]


def _remove_uavs(document: dict[str, Any], gone: list[UavAt], source: str) -> None:
    """The residual fleet without the UAVs that fly no more."""
    fleet = document["fleet"]
    if "types" not in fleet:
        fleet["size"] = fleet["size"] - len(gone)
        left = fleet["size"]
    else:
        for u in gone:
            t = next(t for t in fleet["types"] if t["name"] == u.uav_type)
            t["count"][u.centre] -= 1
        left = sum(n for t in fleet["types"] for n in t["count"].values())
    if left < 1:
        raise ScenarioError(f"{source}: no UAV is left to fly (landed, or out of service on "
                            "the ground)")


def _in_flight(u: UavAt, out: bool, grid, blocked, speed: float, cruise_limit: float,
               notes: list[str]) -> dict[str, Any]:
    """The ``[[fleet.in_flight]]`` entry of a UAV in the air, out of any new no-fly zone."""
    position, ready, used = u.position, u.ready, u.battery_used
    if blocked is not None and _inside(grid, blocked, position):
        exit_ = _way_out(grid, blocked, position)
        metres = float(np.linalg.norm(exit_ - position))
        notes.append(f"{u.label} is inside a new obstacle at {_where(position)}: it leaves "
                     f"it first, {metres:.1f} m to {_where(exit_)}")
        position, ready = exit_, ready + metres / speed
        used += metres / speed / cruise_limit
    return {"label": u.label, "centre": u.centre, "type": u.uav_type,
            "position": [float(x) for x in position], "ready": float(ready),
            "battery_used": float(min(used, 1.0)), "out_of_service": out}


def _inside(grid, blocked: np.ndarray, position) -> bool:
    cell = cell_of(grid, np.asarray(position, dtype=float))
    return cell is not None and bool(blocked[cell])


def _way_out(grid, blocked: np.ndarray, position: np.ndarray) -> np.ndarray:
    """The centre of the free cell nearest to ``position`` (metres)."""
    _, nearest = ndimage.distance_transform_edt(blocked, return_indices=True)
    cell = cell_of(grid, position)
    free = np.array([nearest[axis][cell] for axis in range(3)], dtype=float)
    return (free + 0.5) * grid.resolution


def _where(position) -> str:
    return "(" + ", ".join(f"{x:.1f}" for x in position) + ")"


def _inserted(scenario: Scenario, fm: FlightMap, continuation, new_points: list[int]):
    """The continuation with each new point inserted, in turn, where the plan's penalised
    cost grows least (the evaluator prices every position of every route, and a route of a
    free UAV on the ground of each centre and type)."""
    if not new_points:
        return tuple(continuation)
    params = params_from_scenario(scenario)
    # one more route for each kind of UAV on the ground of which one is free
    ground = Counter(v for v in fleet_names(scenario) if len(v) == 2)
    ground.subtract(v for v, _ in continuation if len(v) == 2)
    routes = ([(v, list(r)) for v, r in continuation]
              + [(v, []) for v, free in ground.items() if free > 0])

    def cost(option):
        flown = [(v, r) for v, r in option if r]
        plan = evaluate(scenario, [r for _, r in flown], vehicles=[v for v, _ in flown],
                        params=params, flight_map=fm, with_paths=False)
        return penalised_cost(plan, fm.distances, params)

    for pid in new_points:
        options = [[(v, r[:j] + [pid] + r[j:] if i == k else r) for i, (v, r) in
                    enumerate(routes)] for k, (_, route) in enumerate(routes)
                   for j in range(len(route) + 1)]
        routes = min(options, key=cost)
    return tuple((v, tuple(r)) for v, r in routes if r)
