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
class Start:
    """Where and when a UAV begins its route: from matrix row ``origin`` (None: its centre),
    not before ``ready`` seconds, with ``used`` of its battery spent; ``airborne``: it is
    flying already (a :class:`jaxga.scenario.InFlight`), so its fixed cost is spent, it
    hovers while it waits to fly on, and it flies home even with no point left."""

    origin: int | None = None
    ready: float = 0.0
    used: float = 0.0
    airborne: bool = False


@dataclasses.dataclass(frozen=True)
class Vehicle:
    """What flies a route: the matrix row of its centre (``depot``), the parameters of its
    UAV type, the names a plan shows (None where the scenario names neither; ``label`` for
    a UAV in flight) and where it starts."""

    depot: int
    params: Params
    centre: str | None = None
    uav_type: str | None = None
    start: Start = Start()
    label: str | None = None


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
    t, c = (scenario.uav_types or (scenario.fleet,))[uav_type], scenario.costs
    return {"speed": t.speed, "cruise_limit": t.cruise_limit, "hover_limit": t.hover_limit,
            "capacity": max(total_load, 1.0) if t.capacity is None else t.capacity,
            **{k: getattr(c, k) if getattr(t, k, None) is None else getattr(t, k)
               for k in TYPE_RATES}}


def route_vehicles(scenario, params: Params, vehicles, count: int) -> list[Vehicle]:
    """The :class:`Vehicle` of each of ``count`` routes from their (centre id, type name)
    pairs, or (centre, type, label) for a UAV in flight (see :func:`jaxga.evaluate.evaluate`;
    the names ``depot`` and ``default`` where the scenario names no centre or type)."""
    if vehicles is not None and len(vehicles) != count:
        raise RouteError(f"vehicles: {len(vehicles)} (centre, type) pair(s) for {count} routes")
    out = []
    for r, named in enumerate(vehicles or [(None, None)] * count):
        centre, uav_type, label = (*named, None)[:3]
        c = _named(scenario.centre_ids, centre, "centre", r)
        t = _named(scenario.type_names, uav_type, "UAV type", r)
        flight = None if label is None else _flight(scenario, label, c, t, r)
        out.append(vehicle(scenario, params, (c, t, flight)))
    return out


def vehicle(scenario, params: Params, uav: tuple[int, int, int | None]) -> Vehicle:
    """The :class:`Vehicle` of a UAV of :func:`fleet_uavs`: (centre index, type index, index
    of its entry in ``scenario.in_flight`` or None)."""
    c, t, flight = uav
    return Vehicle(scenario.centre_node(c), type_params(params, scenario, t),
                   scenario.centre_ids[c], scenario.type_names[t], launch(scenario, flight),
                   None if flight is None else scenario.in_flight[flight].label)


def launch(scenario, flight: int | None) -> Start:
    """The :class:`Start` of a UAV on the ground (``flight`` None: from its centre at the
    scenario's start) or of the UAV in flight of that index."""
    if flight is None:
        return Start(ready=scenario.start)
    u = scenario.in_flight[flight]
    return Start(scenario.flight_node(flight), u.ready, u.battery_used, True)


def _flight(scenario, label: str, centre: int, uav_type: int, route: int) -> int:
    """The index of the UAV in flight ``label``, which must be of that centre and type."""
    labels = [u.label for u in scenario.in_flight]
    if label not in labels:
        raise RouteError(f"routes: route {route + 1} names UAV {label!r}, which is not in "
                         f"flight in the scenario ({', '.join(labels) or 'none is'})")
    u = scenario.in_flight[labels.index(label)]
    if (u.centre, u.uav_type) != (scenario.centre_ids[centre], scenario.type_names[uav_type]):
        raise RouteError(f"routes: route {route + 1} names UAV {label!r} of "
                         f"{u.centre}/{u.uav_type} as one of "
                         f"{scenario.centre_ids[centre]}/{scenario.type_names[uav_type]}")
    return labels.index(label)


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
    (``stationed``, on the first route beyond; a UAV in flight flying two routes), and points
    a route's UAV may not serve (``type``: its type may not, or it is out of service)."""
    out = []
    for label, used in Counter(v.label for v in flown if v.label is not None).items():
        if used > 1:  # a UAV in flight flies one route
            beyond = [r for r, v in enumerate(flown) if v.label == label][1]
            out.append(Violation("stationed", float(used - 1), route=beyond))
    counts = Counter((v.uav_type, v.centre) for v in flown)
    for (uav_type, centre), used in counts.items():
        t = scenario.type_names.index(uav_type)
        stationed = (scenario.uav_types[t].count.get(centre, 0) if scenario.uav_types
                     else scenario.fleet.size)
        if used > stationed:
            beyond = [r for r, v in enumerate(flown)
                      if (v.uav_type, v.centre) == (uav_type, centre)][stationed]
            out.append(Violation("stationed", float(used - stationed), route=beyond))
    allowed = dict(zip(scenario.ids.tolist(), scenario.point_types or [None] * scenario.n))
    idle = {u.label for u in scenario.in_flight if u.out_of_service}
    for r, (v, route) in enumerate(zip(flown, routes)):
        out += [Violation("type", 1.0, point=visit.point, route=r) for visit in route.schedule
                if v.label in idle
                or allowed[visit.point] is not None and v.uav_type not in allowed[visit.point]]
    return out


def fleet_uavs(scenario) -> list[tuple[int, int, int | None]]:
    """Every UAV of the scenario's fleet as (centre index, type index, index of its entry in
    ``scenario.in_flight`` or None), by type, then centre, those in flight first (the order
    of the engine's rows, :func:`fleet_rows`)."""
    counts = ([{c: t.count.get(c, 0) for c in scenario.centre_ids} for t in scenario.uav_types]
              or [{scenario.centre_ids[0]: scenario.fleet.size}])
    out = []
    for t, count in enumerate(counts):
        for c, centre in enumerate(scenario.centre_ids):
            flying = [k for k, u in enumerate(scenario.in_flight)
                      if (u.centre, u.uav_type) == (centre, scenario.type_names[t])]
            out += [(c, t, k) for k in flying]
            out += [(c, t, None)] * (count.get(centre, 0) - len(flying))
    return out


def fleet_rows(scenario, params: Params) -> Vehicles:
    """The engine's UAVs of a scenario of several centres or types, every type's numbers as
    its table gives them (``params`` for the loads): one row per UAV of :func:`fleet_uavs`,
    then a spare row that may serve no point."""
    uavs = fleet_uavs(scenario)
    numbers = [_type_numbers(scenario, t, float(np.sum(params.load)))
               for t in range(len(scenario.type_names))]
    allowed = scenario.point_types or [None] * scenario.n
    barred = np.array([[0.0] + [float(k is not None and scenario.type_names[t] not in k
                                      or _out_of_service(scenario, flight)) for k in allowed]
                        for _, t, flight in uavs] + [[0.0] + [1.0] * scenario.n])
    rows = uavs + [uavs[0][:2] + (None,)]  # the spare flies as the first UAV, on the ground
    starts = [launch(scenario, uav[2]) for uav in rows]
    row_of = lambda f: np.array([float(f(uav, start)) for uav, start in zip(rows, starts)])  # noqa: E731
    return Vehicles(
        depot=row_of(lambda uav, _: scenario.centre_node(uav[0])),
        uav_type=row_of(lambda uav, _: uav[1]),
        barred=barred,
        **{name: np.array([float(kind[name]) for kind in numbers]) for name in VEHICLE_FIELDS},
        kinds=np.array([float(uavs.index(kind)) for kind in dict.fromkeys(uavs)]),
        origin=row_of(lambda uav, s: scenario.centre_node(uav[0]) if s.origin is None
                      else s.origin),
        ready=row_of(lambda _, s: s.ready), used=row_of(lambda _, s: s.used),
        airborne=row_of(lambda _, s: s.airborne))


def _out_of_service(scenario, flight: int | None) -> bool:
    return flight is not None and scenario.in_flight[flight].out_of_service


def fleet_names(scenario) -> list[tuple[str, str] | tuple[str, str, str]]:
    """:func:`row_vehicle` of every UAV of the fleet, in the engine's row order."""
    return [row_vehicle(scenario, row) for row in range(len(fleet_uavs(scenario)))]


def row_vehicle(scenario, row: int) -> tuple[str, str] | tuple[str, str, str]:
    """The (centre id, type name) of the engine's row ``row`` (:func:`fleet_rows`), with
    the label of a UAV in flight."""
    centre, uav_type, flight = fleet_uavs(scenario)[row]
    names = scenario.centre_ids[centre], scenario.type_names[uav_type]
    return names if flight is None else names + (scenario.in_flight[flight].label,)


def unserved_points(scenario) -> list[int]:
    """Ids of the points whose allowed types have no UAV at any centre (no plan serves
    them)."""
    stationed = {t.name for t in scenario.uav_types if t.size > 0}
    return [int(i) for i, k in zip(scenario.ids, scenario.point_types or [])
            if k is not None and not stationed & set(k)]
