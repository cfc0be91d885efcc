"""Scenarios: the factory, the fleet, the costs and the inspection points (docs/model.md).

A :class:`Scenario` is a validated problem instance. It is read from a TOML document by
:mod:`jaxga.scenario_io` (``load_scenario``, ``scenario_from_document``), or built from a
distance matrix (``scenario_from_matrices``), and checked once there (:mod:`jaxga.validate`):
every later stage may assume a well-formed problem. Units are metres, seconds and yuan
throughout; docs/scenarios.md describes the document.

Its distances come from one of three sources (:attr:`Scenario.metric`): shortest flyable paths
on the occupancy grid (``"grid"``), straight lines between the positions (``"euclidean"``, no
grid), or a given matrix (``"matrix"``, no grid; positions then only for drawing).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from typing import Any

import numpy as np

from .errors import ScenarioError
from .grid import Grid, obstacle_table


@dataclasses.dataclass(frozen=True)
class Fleet:
    """At most ``size`` identical UAVs flying at ``speed`` m/s with battery limits ``cruise_limit``
    (alpha, seconds of flight) and ``hover_limit`` (delta, seconds of hover), each carrying at
    most ``capacity`` units of the points' ``load`` (None: no limit)."""

    size: int
    speed: float
    cruise_limit: float
    hover_limit: float
    capacity: float | None = None


@dataclasses.dataclass(frozen=True)
class Centre:
    """A security centre: UAVs take off there and return to it. ``id`` names it (a string),
    ``position`` in metres, shape (d,)."""

    id: str
    position: np.ndarray


@dataclasses.dataclass(frozen=True)
class UavType:
    """A type of UAV: its speed (m/s), battery limits (seconds of flight and of hover), payload
    capacity (None: no limit), cost rates (yuan; None: those of ``[costs]``) and how many of it
    stand at each centre (``count``: centre id -> UAVs, centres without any left out)."""

    name: str
    speed: float
    cruise_limit: float
    hover_limit: float
    count: dict[str, int]
    capacity: float | None = None
    fixed: float | None = None
    flight_per_m: float | None = None
    hover_per_s: float | None = None

    @property
    def size(self) -> int:
        """UAVs of this type over all centres."""
        return sum(self.count.values())


@dataclasses.dataclass(frozen=True)
class InFlight:
    """A UAV already airborne when the plan begins (a re-plan, docs/replan.md): it flies on from
    ``position`` (metres, (d,)) once ``ready`` (seconds: the end of an inspection in progress,
    else the plan's start), has used ``battery_used`` of its battery, and lands at its centre.
    Its fixed cost is already spent; hovering before it flies on counts as hover. ``label``
    names it in plans (for example ``UAV 2``); ``centre`` and ``uav_type`` name one UAV of
    that centre's count of that type. ``out_of_service``: it serves no point, only flies
    home."""

    label: str
    centre: str
    uav_type: str
    position: np.ndarray
    ready: float
    battery_used: float
    out_of_service: bool = False


TYPE_RATES = ("fixed", "flight_per_m", "hover_per_s")
"""The cost rates a UAV type may set for itself (else ``[costs]``'s)."""


@dataclasses.dataclass(frozen=True)
class Costs:
    """Cost rates of formula (4): ``fixed`` yuan per UAV used (C_e), ``flight_per_m`` (C_d),
    ``hover_per_s`` (C_h), ``early_per_s`` (theta1) and ``late_per_s`` (theta2)."""

    fixed: float
    flight_per_m: float
    hover_per_s: float
    early_per_s: float
    late_per_s: float


@dataclasses.dataclass(frozen=True, eq=False)
class Scenario:
    """A validated problem instance.

    Attributes:
        name: the scenario's name.
        grid: the factory map; None for a scenario without one (Euclidean or given distances).
        depot: depot position, metres, shape (d,) with d = 3 on a grid, 2 or 3 without one;
            None for given distances without positions.
        fleet: UAV count, speed and battery limits.
        costs: cost rates.
        policy: timing policy, ``"wait"``, ``"no_wait"`` or ``"flexible"`` (docs/model.md).
        ids: point ids in file order, shape (n,) int; the depot is id 0.
        positions: point positions, metres, shape (n, d); None when the depot has none.
        windows: agreed windows ``[s, e]``, seconds, shape (n, 2).
        tolerances: maximum tolerance windows ``[S, E]``, seconds, shape (n, 2).
        service: inspection times ``A``, seconds, shape (n,).
        distances: the given distance matrix, metres, float64 (n + 1, n + 1), the depot first;
            None when the distances come from the grid or the positions.
        load: what each point's visit loads onto its UAV (units of ``fleet.capacity``), shape
            (n,); None when no point has a load.
        centres: the security centres of a ``[[depots]]`` document, the first at ``depot``;
            empty for a single ``[depot]``. Matrix rows: the first centre is row 0, the others
            follow the points (:meth:`centre_node`).
        uav_types: the UAV types of a ``[[fleet.types]]`` document; empty for the numbers of
            ``[fleet]``. ``fleet`` then holds the first type's numbers and ``size`` the UAVs
            of every type.
        point_types: per point, the names of the types allowed to serve it (None: any), or
            None when no point restricts them.
        start: seconds, the earliest take-off of any UAV (``[timing] start``; a re-plan's
            time).
        in_flight: the UAVs already airborne (:class:`InFlight`; ``[[fleet.in_flight]]``).
            Matrix rows: their positions follow the other centres.
        retired: ids of the points the day's earlier plans inspected or dropped
            (``[timing] retired``; a re-plan writes them): no new point may take one.
        source: where the scenario came from (a path or ``"<memory>"``), for messages.
        reader: how to read ``source`` again when it is not a scenario document (for
            example ``{"format": "solomon", ...}``, :func:`jaxga.read_solomon`'s options);
            None for a document.
    """

    name: str
    grid: Grid | None
    depot: np.ndarray | None
    fleet: Fleet
    costs: Costs
    policy: str
    ids: np.ndarray
    positions: np.ndarray | None
    windows: np.ndarray
    tolerances: np.ndarray
    service: np.ndarray
    distances: np.ndarray | None = None
    load: np.ndarray | None = None
    centres: tuple[Centre, ...] = ()
    uav_types: tuple[UavType, ...] = ()
    point_types: tuple[tuple[str, ...] | None, ...] | None = None
    start: float = 0.0
    in_flight: tuple[InFlight, ...] = ()
    retired: tuple[int, ...] = ()
    source: str = "<memory>"
    reader: dict[str, Any] | None = None

    def with_source(self, source: str, reader: dict[str, Any] | None = None) -> Scenario:
        """The same scenario, read from ``source`` by ``reader`` (see the attributes)."""
        return dataclasses.replace(self, source=source, reader=reader)

    @property
    def n(self) -> int:
        """Number of inspection points (the depot excluded)."""
        return int(self.ids.shape[0])

    @property
    def node_ids(self) -> np.ndarray:
        """Ids of the distance matrix's rows: the depot 0, then the points in file order, then
        the other centres and the UAVs in flight (0 each: a route's ends are id 0 whatever its
        centre)."""
        extra = len(self.centres[1:]) + len(self.in_flight)
        return np.concatenate([[0], self.ids, np.zeros(extra)]).astype(int)

    @property
    def node_positions(self) -> np.ndarray | None:
        """Positions of the matrix's rows (the depot, the points, the other centres, the UAVs
        in flight), metres, shape (N, d); None without."""
        if self.depot is None:
            return None
        return np.vstack([self.depot[None, :], self.positions,
                          *[c.position[None, :] for c in self.centres[1:]],
                          *[u.position[None, :] for u in self.in_flight]])

    @property
    def node_labels(self) -> list[str]:
        """The matrix's rows as messages name them: ``depot`` (``centre north`` for a named
        one), ``point 7``..."""
        centres = [f"centre {c.id}" for c in self.centres] or ["depot"]
        return (centres[:1] + [f"point {int(i)}" for i in self.ids] + centres[1:]
                + [f"{u.label} (in flight)" for u in self.in_flight])

    @property
    def centre_ids(self) -> tuple[str, ...]:
        """The centres' ids, ``("depot",)`` for a single ``[depot]``."""
        return tuple(c.id for c in self.centres) or ("depot",)

    @property
    def type_names(self) -> tuple[str, ...]:
        """The UAV types' names, ``("default",)`` for the numbers of ``[fleet]``."""
        return tuple(t.name for t in self.uav_types) or ("default",)

    @property
    def mixed(self) -> bool:
        """Whether the fleet's UAVs differ: several centres or UAV types, UAVs in flight, or
        a start after 0 (the engine then gives every UAV a row of its own)."""
        return (len(self.centre_ids) > 1 or len(self.type_names) > 1 or bool(self.in_flight)
                or self.start > 0)

    @property
    def named(self) -> bool:
        """Whether the scenario names its centres or types (``[[depots]]``,
        ``[[fleet.types]]``), so that plans show them."""
        return bool(self.centres or self.uav_types)

    def centre_node(self, centre: int) -> int:
        """The matrix row of the centre of index ``centre`` (0 for the first)."""
        return 0 if centre == 0 else self.n + centre

    def flight_node(self, flight: int) -> int:
        """The matrix row of the position of the UAV in flight of index ``flight``."""
        return self.n + len(self.centre_ids) + flight

    def require_single_fleet(self, what: str) -> None:
        """Refuse a scenario with several centres or UAV types for ``what`` (a stage that
        models one of each), with a one-line error.

        Raises:
            ScenarioError: naming the scenario, its centres and types.
        """
        if self.mixed:
            flying = (f", {len(self.in_flight)} UAV(s) in flight" if self.in_flight else "")
            start = f", a start at {self.start:g} s" if self.start > 0 else ""
            raise ScenarioError(
                f"scenario {self.name!r} has {len(self.centre_ids)} centre(s) "
                f"({', '.join(self.centre_ids)}) and {len(self.type_names)} UAV type(s) "
                f"({', '.join(self.type_names)}){flying}{start}: not yet supported by {what}, "
                "which takes one centre and one type of UAVs all at it from time 0 (the "
                "memetic variant, evaluate and export take them: docs/scenarios.md)")

    @property
    def loads(self) -> np.ndarray:
        """Each point's load, shape (n,): zeros when the scenario has none."""
        return np.zeros(self.n) if self.load is None else self.load

    @property
    def metric(self) -> str:
        """Where the distances come from: ``"grid"`` (shortest flyable paths on the grid),
        ``"euclidean"`` (straight lines between the positions) or ``"matrix"`` (given)."""
        if self.grid is not None:
            return "grid"
        return "euclidean" if self.distances is None else "matrix"

    def fingerprint(self) -> str:
        """A hex digest of everything in the scenario (the distance matrix included, when
        given), for reproducibility records."""
        return hashlib.sha256(json.dumps(self.to_document(), sort_keys=True).encode()).hexdigest()

    def to_document(self) -> dict[str, Any]:
        """The scenario as a TOML-shaped dictionary (the inverse of
        :func:`jaxga.scenario_io.scenario_from_document`)."""
        document: dict[str, Any] = {"name": self.name}
        if self.grid is not None:
            document["grid"] = {
                "shape": list(self.grid.shape),
                "resolution": self.grid.resolution,
                "connectivity": self.grid.connectivity,
                "obstacles": [obstacle_table(ob) for ob in self.grid.obstacles],
                **{name: getattr(self.grid, name) for name in ("max_altitude", "min_altitude")
                   if getattr(self.grid, name) is not None},
                **({"paths": self.grid.paths} if self.grid.paths != "grid" else {}),
                **({} if self.grid.max_turn is None else {"max_turn": self.grid.max_turn,
                                                          "turn_metres": self.grid.turn_metres}),
            }
        elif self.distances is None:
            document["grid"] = {"metric": "euclidean"}
        else:
            document["distances"] = self.distances.tolist()
        if self.centres:
            document["depots"] = [{"id": c.id, "position": c.position.tolist()}
                                  for c in self.centres]
        elif self.depot is not None:
            document["depot"] = {"position": self.depot.tolist()}
        positions = self.positions if self.positions is not None else [None] * self.n
        loads = [None] * self.n if self.load is None else self.load
        allowed = self.point_types or [None] * self.n
        if self.uav_types:
            fleet = {"types": [{k: v for k, v in dataclasses.asdict(t).items() if v is not None}
                               for t in self.uav_types]}
        else:
            fleet = {k: v for k, v in dataclasses.asdict(self.fleet).items() if v is not None}
        if self.in_flight:
            fleet["in_flight"] = [{"label": u.label, "centre": u.centre, "type": u.uav_type,
                                   "position": u.position.tolist(), "ready": u.ready,
                                   "battery_used": u.battery_used,
                                   **({"out_of_service": True} if u.out_of_service else {})}
                                  for u in self.in_flight]
        timing = {"policy": self.policy, **({"start": self.start} if self.start else {}),
                  **({"retired": list(self.retired)} if self.retired else {})}
        return {
            **document,
            "fleet": fleet,
            "costs": dataclasses.asdict(self.costs),
            "timing": timing,
            "points": [
                {
                    "id": int(i),
                    **({} if p is None else {"position": p.tolist()}),
                    "window": w.tolist(),
                    "tolerance": t.tolist(),
                    "service": float(a),
                    **({} if q is None else {"load": float(q)}),
                    **({} if k is None else {"types": list(k)}),
                }
                for i, p, w, t, a, q, k in zip(
                    self.ids, positions, self.windows, self.tolerances, self.service, loads,
                    allowed)
            ],
        }
