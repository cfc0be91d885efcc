"""A plan: routes with their schedules, cost split and violations (docs/model.md, docs/cli.md).

Plans are produced by the reference evaluator (:mod:`jaxga.evaluate`); this module holds the
data and its JSON form, which scripts rely on (docs/cli.md, "The plan document").
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import RouteError


@dataclasses.dataclass(frozen=True)
class Visit:
    """One inspection. Times in seconds from the start of the day.

    Attributes:
        point: point id.
        arrival: arrival time a_i.
        start: inspection start b_i.
        wait: seconds hovered between arrival and start.
        end: inspection end b_i + A_i.
        early: seconds the start lies before the agreed window (0 if not).
        late: seconds the start lies after the agreed window (0 if not).
        penalty: window penalty, yuan (formula 5).
        window: the agreed window ``(s, e)``.
        tolerance: the maximum tolerance window ``(S, E)``.
    """

    point: int
    arrival: float
    start: float
    wait: float
    end: float
    early: float
    late: float
    penalty: float
    window: tuple[float, float]
    tolerance: tuple[float, float]


@dataclasses.dataclass(frozen=True)
class Violation:
    """A broken constraint. ``kind`` is one of ``early`` / ``late`` (start outside the tolerance
    window, ``amount`` seconds), ``battery`` (``amount``: fraction above a full battery),
    ``capacity`` (``amount``: fraction of the capacity above it), ``fleet`` (``amount``: UAVs
    above the fleet size), ``stationed`` (``amount``: routes of the route's type from its
    centre beyond the UAVs stationed there; on the first of them), ``type`` (the route's UAV
    may not serve the point: its type, or it is out of service), ``unvisited`` and ``repeated`` (a point not inspected, or
    inspected more than once)."""

    kind: str
    amount: float
    point: int | None = None
    route: int | None = None

    def describe(self) -> str:
        """A one-line description for people."""
        where = []
        if self.route is not None:
            where.append(f"route {self.route + 1}")
        if self.point is not None:
            where.append(f"point {self.point}")
        prefix = f"{', '.join(where)}: " if where else ""
        text = {
            "early": f"starts {self.amount:.1f} s before its tolerance window",
            "late": f"starts {self.amount:.1f} s after its tolerance window",
            "battery": f"needs {100 * (1 + self.amount):.1f} % of a battery",
            "capacity": f"carries {100 * (1 + self.amount):.1f} % of a UAV's capacity",
            "fleet": f"{self.amount:g} more UAV(s) than the fleet has",
            "stationed": f"{self.amount:g} more UAV(s) of its type than its centre has, "
                         "from here on",
            "type": "may not be served by the route's UAV (its type, or it is out of service)",
            "unvisited": "is not inspected",
            "repeated": f"is inspected {self.amount + 1:g} times",
        }[self.kind]
        return prefix + text


@dataclasses.dataclass(frozen=True)
class Route:
    """One UAV's sortie.

    Attributes:
        points: node ids, depot first and last: ``(0, i1, ..., im, 0)``.
        distance: metres flown.
        flight_s: seconds in flight (distance / speed).
        hover_s: seconds hovering: inspections plus in-air waiting.
        battery: fraction of a battery used, ``flight_s / alpha + hover_s / delta``.
        depart: take-off time, seconds.
        return_: landing time, seconds.
        schedule: the visits in order.
        path: A* waypoints depot to depot, metres, shape (k, 3); None when not computed.
        load: the points' loads summed, units of the fleet's capacity.
        centre: the id of its security centre, where the scenario names them; else None.
        uav_type: the name of its UAV type, where the scenario names them; else None.
        uav: the label of a UAV that was in flight when the plan began (it flies from where
            it was, ``points[0]`` standing for that position); None for a take-off from its
            centre.
    """

    points: tuple[int, ...]
    distance: float
    flight_s: float
    hover_s: float
    battery: float
    depart: float
    return_: float
    schedule: tuple[Visit, ...]
    path: np.ndarray | None = None
    load: float = 0.0
    centre: str | None = None
    uav_type: str | None = None
    uav: str | None = None

    @property
    def vehicle(self) -> tuple[str | None, ...]:
        """What flies it as :func:`jaxga.evaluate` names it: ``(centre, type)``, with the
        label of a UAV in flight third."""
        return (self.centre, self.uav_type) + (() if self.uav is None else (self.uav,))


@dataclasses.dataclass(frozen=True)
class Plan:
    """A route set as evaluated by the oracle.

    Attributes:
        routes: the UAVs' sorties (non-empty routes only).
        costs: the split of formula (4): ``fixed`` (C_e K), ``flight`` (C_d sum d),
            ``hover`` (C_h sum A), ``penalty`` (sum of window penalties), yuan.
        violations: every broken constraint; empty for a plan that may be flown.
        policy: the timing policy used.
    """

    routes: tuple[Route, ...]
    costs: dict[str, float]
    violations: tuple[Violation, ...]
    policy: str

    @property
    def cost(self) -> float:
        """Objective C of formula (4), yuan, without any infeasibility penalty."""
        return float(sum(self.costs.values()))

    @property
    def uavs(self) -> int:
        """K, the number of UAVs used."""
        return len(self.routes)

    @property
    def distance(self) -> float:
        """Total metres flown."""
        return float(sum(r.distance for r in self.routes))

    @property
    def feasible(self) -> bool:
        """True when the plan breaks no constraint."""
        return not self.violations

    def to_dict(self) -> dict[str, Any]:
        """The plan document of docs/cli.md (plain JSON types)."""
        return {
            "cost": self.cost,
            "costs": dict(self.costs),
            "uavs": self.uavs,
            "distance": self.distance,
            "feasible": self.feasible,
            "policy": self.policy,
            "violations": [
                {**dataclasses.asdict(v), "message": v.describe()} for v in self.violations
            ],
            "routes": [
                {
                    **({} if r.centre is None else {"centre": r.centre}),
                    **({} if r.uav_type is None else {"type": r.uav_type}),
                    **({} if r.uav is None else {"uav": r.uav}),
                    "points": list(r.points),
                    "distance": r.distance,
                    "flight_s": r.flight_s,
                    "hover_s": r.hover_s,
                    "battery": r.battery,
                    "load": r.load,
                    "depart": r.depart,
                    "return": r.return_,
                    "schedule": [dataclasses.asdict(v) for v in r.schedule],
                    "path": [] if r.path is None else np.round(r.path, 6).tolist(),
                }
                for r in self.routes
            ],
        }


def strip_depot(nodes, route: int) -> list[int]:
    """A route's point ids without the depot (0) at its ends.

    Raises:
        RouteError: the depot stands inside the route (``route`` is its 1-based number).
    """
    nodes = list(nodes)
    if nodes and nodes[0] == 0:
        nodes = nodes[1:]
    if nodes and nodes[-1] == 0:
        nodes = nodes[:-1]
    if 0 in nodes:
        raise RouteError(f"routes: route {route} passes the depot in its middle")
    return nodes


def parse_routes(text: str) -> list[list[int]]:
    """The routes of the command-line form of :func:`parse_sorties`, as point ids without the
    depot.

    Examples:
        >>> parse_routes("0-2-16-0; 14-5")
        [[2, 16], [14, 5]]
    """
    return parse_sorties(text)[0]


def parse_sorties(text: str) -> tuple[list[list[int]], list[tuple[str | None, str | None]]]:
    """Routes from the command-line form ``"0-2-16-0;0-14-5-0"`` (depot ends optional), each
    optionally led by its centre and UAV type, ``"north/quad-s: 0-2-16-0"`` (either may be
    left empty: ``"north/: ..."``).

    Returns:
        The routes as point ids without the depot, and each route's (centre, type), None
        where not given.

    Raises:
        RouteError: a part is not a whole number, or the depot appears inside a route.

    Examples:
        >>> parse_sorties("0-2-16-0; 14-5")
        ([[2, 16], [14, 5]], [(None, None), (None, None)])
        >>> parse_sorties("north/quad-s: 2-16; south/: 5")[1]
        [('north', 'quad-s'), ('south', None)]
    """
    routes, vehicles = [], []
    for k, part in enumerate(p.strip() for p in text.split(";")):
        if not part:
            continue
        vehicle, _, ids = part.rpartition(":")
        centre, slash, uav_type = vehicle.partition("/")
        if vehicle and not slash:
            raise RouteError(f"routes: route {k + 1} {part!r}: name its vehicle as "
                             "CENTRE/TYPE: before the ids, e.g. north/quad-s: 0-2-16-0")
        try:
            nodes = [int(x) for x in ids.split("-")]
        except ValueError:
            raise RouteError(f"routes: route {k + 1} {part!r} is not a list of ids like 0-2-16-0") from None
        routes.append(strip_depot(nodes, k + 1))
        vehicles.append((centre.strip() or None, uav_type.strip() or None))
    return routes, vehicles


def routes_from_plan(document: Any, source: str = "the document") -> list[list[int]]:
    """The routes of a plan document (:meth:`Plan.to_dict`, as ``plan.json`` holds it), or of
    the ``best`` plan of a solve document (``solve.json``), as point ids without the depot.

    Raises:
        RouteError: naming ``source`` and what it lacks.

    Examples:
        >>> routes_from_plan({"routes": [{"points": [0, 2, 16, 0]}, {"points": [0, 5, 0]}]})
        [[2, 16], [5]]
        >>> routes_from_plan({"best": {"routes": [{"points": [0, 3, 0]}]}})
        [[3]]
    """
    plan = document.get("best", document) if isinstance(document, Mapping) else None
    routes = plan.get("routes") if isinstance(plan, Mapping) else None
    if not isinstance(routes, list) or not routes:
        raise RouteError(f"{source}: not a plan: no 'routes' list (nor a 'best' plan holding "
                         "one), as jaxga solve --out writes in plan.json")
    out = []
    for k, route in enumerate(routes):
        points = route.get("points") if isinstance(route, Mapping) else None
        if (not isinstance(points, list)
                or not all(isinstance(p, int) and not isinstance(p, bool) for p in points)):
            raise RouteError(f"{source}: route {k + 1} has no 'points' list of point ids")
        out.append(strip_depot(points, k + 1))
    return out


def vehicles_from_plan(document: Any) -> list[tuple[str | None, ...]]:
    """Each route's ``(centre, type)`` in a plan document (see :func:`routes_from_plan`), None
    where a route names none (a plan of a scenario without named centres or types), and the
    label of a UAV in flight third where the route names one (``uav``).

    Examples:
        >>> vehicles_from_plan({"routes": [{"centre": "north", "type": "quad-s",
        ...                                 "points": [0, 2, 0]}, {"points": [0, 5, 0]}]})
        [('north', 'quad-s'), (None, None)]
    """
    routes_from_plan(document)  # the same checks of the document
    plan = document.get("best", document)
    named = lambda r, key: r.get(key) if isinstance(r.get(key), str) else None  # noqa: E731
    return [(named(r, "centre"), named(r, "type"))
            + (() if named(r, "uav") is None else (named(r, "uav"),)) for r in plan["routes"]]


def read_document(path: str | Path) -> Any:
    """The JSON document in the file ``path``.

    Raises:
        RouteError: the file cannot be read or is not JSON.
    """
    try:
        return json.loads(Path(path).read_text())
    except OSError as exc:
        raise RouteError(f"{path}: cannot be read: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise RouteError(f"{path}: not JSON ({exc})") from None


def read_routes(path: str | Path) -> list[list[int]]:
    """The routes of the plan document in the JSON file ``path`` (see :func:`routes_from_plan`).

    Raises:
        RouteError: the file cannot be read, is not JSON, or holds no plan.
    """
    return routes_from_plan(read_document(path), str(path))
