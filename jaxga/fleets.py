"""Several security centres and UAV types: what flies each route (docs/scenarios.md, "Several
centres and UAV types").

The oracle flies a route as a :class:`Vehicle` (its centre's matrix row and its type's
parameters) and checks the plan against where the UAVs stand (:func:`station_violations`).
The engine gives every UAV of such a fleet a row of the solution's ``(R, L)`` array
(:func:`fleet_rows`, :class:`jaxga.params.Vehicles`): a route's row is the UAV that flies it, so
the counts per centre and type hold by construction.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Sequence

import numpy as np

from .errors import ParameterError, RouteError
from .params import VEHICLE_FIELDS, Params, Vehicles
from .plan import Route, Violation
from .scenario import TYPE_RATES


@dataclasses.dataclass(frozen=True)
class Vehicle:
    """What flies a route: the matrix row of its centre (``depot``), the parameters of its
    UAV type, and the names a plan shows (None where the scenario names neither)."""

    depot: int
    params: Params
    centre: str | None = None
    uav_type: str | None = None


def type_params(params: Params, scenario, uav_type: int) -> Params:
    """The parameters of a UAV of the scenario's type ``uav_type`` (an index): its speed,
    battery limits, capacity and rates over ``params``, from ``params.vehicles`` (where
    ``NAME@TYPE`` overrides set them); ``params`` itself in a scenario of one type."""
    if len(scenario.type_names) == 1:
        return params
    v = params.vehicles
    if v is None:
        raise ParameterError("params: a scenario of several UAV types needs every type's "
                             "numbers in params.vehicles, as params_from_scenario gives them")
    return params.replace(**{k: np.asarray(getattr(v, k)[uav_type], dtype=np.float64)
                             for k in VEHICLE_FIELDS})


def _type_numbers(scenario, uav_type: int, total_load: float) -> dict[str, float]:
    """A type's numbers as its table gives them: its speed, battery, capacity (none: the
    total load, at least 1, which no route exceeds) and rates (none: ``[costs]``'s)."""
    t, c = scenario.uav_types[uav_type], scenario.costs
    return {"speed": t.speed, "cruise_limit": t.cruise_limit, "hover_limit": t.hover_limit,
            "capacity": max(total_load, 1.0) if t.capacity is None else t.capacity,
            **{k: getattr(c, k) if getattr(t, k) is None else getattr(t, k)
               for k in TYPE_RATES}}


def route_vehicles(scenario, params: Params, vehicles, count: int) -> list[Vehicle]:
    """The :class:`Vehicle` of each of ``count`` routes from their (centre id, type name)
    pairs (see :func:`jaxga.evaluate.evaluate`; the names ``depot`` and ``default`` where the
    scenario names no centre or type)."""
    if vehicles is not None and len(vehicles) != count:
        raise RouteError(f"vehicles: {len(vehicles)} (centre, type) pair(s) for {count} routes")
    out = []
    for r, (centre, uav_type) in enumerate(vehicles or [(None, None)] * count):
        c = _named(scenario.centre_ids, centre, "centre", r)
        t = _named(scenario.type_names, uav_type, "UAV type", r)
        out.append(Vehicle(scenario.centre_node(c), type_params(params, scenario, t),
                           scenario.centre_ids[c], scenario.type_names[t]))
    return out


def _named(names: tuple[str, ...], name: str | None, what: str, route: int) -> int:
    """The index of ``name`` among ``names``; None is the only one."""
    if name is None:
        if len(names) == 1:
            return 0
        raise RouteError(f"routes: route {route + 1} names no {what}; the scenario has "
                         f"{len(names)} ({', '.join(names)}), so each route names its own")
    if name not in names:
        raise RouteError(f"routes: route {route + 1} names {what} {name!r}, which the scenario "
                         f"does not have ({', '.join(names)})")
    return names.index(name)


def station_violations(scenario, flown: Sequence[Vehicle], routes: Sequence[Route]
                       ) -> list[Violation]:
    """The violations of a plan's non-empty routes (``routes``, flown by ``flown``) against
    where the UAVs stand: more routes of a type from a centre than stand there
    (``stationed``, on the first route beyond), and points a route's type may not serve
    (``type``)."""
    out = []
    counts = Counter((v.uav_type, v.centre) for v in flown)
    for (uav_type, centre), used in counts.items():
        t = scenario.type_names.index(uav_type)
        stationed = (scenario.uav_types[t].count.get(centre, 0) if scenario.uav_types
                     else scenario.fleet.size)
        if used > stationed:
            beyond = [r for r, v in enumerate(flown)
                      if (v.uav_type, v.centre) == (uav_type, centre)][stationed]
            out.append(Violation("stationed", float(used - stationed), route=beyond))
    if scenario.point_types is not None:
        allowed = dict(zip(scenario.ids.tolist(), scenario.point_types))
        for r, (v, route) in enumerate(zip(flown, routes)):
            out += [Violation("type", 1.0, point=visit.point, route=r) for visit in route.schedule
                    if allowed[visit.point] is not None and v.uav_type not in allowed[visit.point]]
    return out


def fleet_uavs(scenario) -> list[tuple[int, int]]:
    """Every UAV of the scenario's fleet as (centre index, type index), by type, then centre
    (the order of the engine's rows, :func:`fleet_rows`)."""
    if not scenario.uav_types:
        return [(0, 0)] * scenario.fleet.size
    return [(scenario.centre_ids.index(c), t) for t, kind in enumerate(scenario.uav_types)
            for c in scenario.centre_ids for _ in range(kind.count.get(c, 0))]


def fleet_rows(scenario, params: Params) -> Vehicles:
    """The engine's UAVs of a scenario of several centres or types, every type's numbers as
    its table gives them (``params`` for the loads): one row per UAV of :func:`fleet_uavs`,
    then a spare row that may serve no point."""
    uavs = fleet_uavs(scenario)
    numbers = [_type_numbers(scenario, t, float(np.sum(params.load)))
               for t in range(len(scenario.type_names))]
    allowed = scenario.point_types or [None] * scenario.n
    barred = np.array([[0.0] + [float(k is not None and scenario.type_names[t] not in k)
                                for k in allowed] for _, t in uavs]
                      + [[0.0] + [1.0] * scenario.n])
    rows = uavs + uavs[:1]  # the spare flies as the first UAV, were it ever to fly
    return Vehicles(
        depot=np.array([float(scenario.centre_node(c)) for c, _ in rows]),
        uav_type=np.array([float(t) for _, t in rows]),
        barred=barred,
        **{name: np.array([float(kind[name]) for kind in numbers]) for name in VEHICLE_FIELDS},
        kinds=np.array([float(uavs.index(kind)) for kind in dict.fromkeys(uavs)]))


def row_vehicle(scenario, row: int) -> tuple[str, str]:
    """The (centre id, type name) of the engine's row ``row`` (:func:`fleet_rows`)."""
    centre, uav_type = fleet_uavs(scenario)[row]
    return scenario.centre_ids[centre], scenario.type_names[uav_type]


def unserved_points(scenario) -> list[int]:
    """Ids of the points whose allowed types have no UAV at any centre (no plan serves
    them)."""
    stationed = {t.name for t in scenario.uav_types if t.size > 0}
    return [int(i) for i, k in zip(scenario.ids, scenario.point_types or [])
            if k is not None and not stationed & set(k)]
