"""The checks of a scenario: each failure is one :class:`ScenarioError` line that names the source,
the field and the offending value (docs/scenarios.md lists the fields and their bounds).

- :class:`DocumentChecks`: one value of a document at a time (tables, numbers, positions,
  obstacles, the distance matrix), as :func:`jaxga.scenario_io.scenario_from_document` reads it.
- :func:`check_windows`: a point's agreed window inside its tolerance window.
- :func:`check_placement`: the depot and the points inside the grid, in free cells, all reachable
  from the depot; the distance search (:mod:`jaxga.distances`) relies on it for its cells.
"""

from __future__ import annotations

import dataclasses
import math
import re
import reprlib
from typing import Any

import numpy as np

from .errors import ScenarioError
from .grid import (PATHS, Box, Cylinder, Grid, Obstacle, altitude_blocked, cell_of, occupancy,
                   reachable)
from .scenario import TYPE_RATES, Costs, Fleet, InFlight, UavType

OBSTACLE_KINDS = ("building", "no_fly")
CONNECTIVITIES = (26, 6)
# How distances are measured: shortest flyable paths on [grid], or straight lines between the
# positions (no grid at all). A document may instead give its own distances matrix.
METRICS = ("grid", "euclidean")
# Bounds that keep every later stage in range.
MAX_CELLS = 2**24  # the occupancy grid and the search's tables grow with it (factory20: 500 000)
MAX_LENGTH = 1e9  # metres, for coordinates and radii: in cells (/ MIN_RESOLUTION) still finite
MIN_RESOLUTION = 1e-6
MAX_LOAD = 1e15  # loads and capacities, as parameter values (the engine's float32 range)
MAX_ID = 2**31 - 1  # ids are read as floats (exact below 2**53) into int64 arrays


class DocumentChecks:
    """Checks of document values that raise :class:`ScenarioError` naming the source and field."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, message: str, value: Any) -> ScenarioError:
        where = f"{field}: " if field else ""
        # reprlib: a value nested too deeply for repr(), or a huge one, still gives one short line
        return ScenarioError(f"{self.source}: {where}{message} (got {reprlib.repr(value)})")

    def table(self, value: Any, field: str, required: tuple[str, ...] = (),
              optional: tuple[str, ...] = ()) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(field, "expected a table", value)
        prefix = f"{field}." if field else ""
        for key in value:
            if key not in required and key not in optional:
                allowed = ", ".join(required + optional)
                raise ScenarioError(
                    f"{self.source}: {prefix}{_key(key)}: unknown key (allowed here: {allowed})"
                )
        for key in required:
            if key not in value:
                raise ScenarioError(f"{self.source}: {prefix}{key}: missing required key")
        return value

    def array(self, value: Any, field: str) -> list[Any]:
        if not isinstance(value, list):
            raise self.fail(field, "expected an array", value)
        return value

    def string(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(field, "expected a non-empty string", value)
        return value

    def name(self, value: Any, field: str) -> str:
        """A centre's id or a UAV type's name: a non-empty string without the characters of
        the ``CENTRE/TYPE:`` form of routes and of ``NAME@TYPE=VALUE`` overrides."""
        name = self.string(value, field)
        if any(c in name for c in "/:;=") or name != name.strip():
            raise self.fail(field, "may not hold '/', ':', ';' or '=', nor start or end with a "
                            "space (routes name a UAV as CENTRE/TYPE: ..., overrides a type "
                            "as NAME@TYPE=VALUE)", name)
        return name

    def choice(self, value: Any, field: str, options: tuple[Any, ...]) -> Any:
        if isinstance(value, bool) or value not in options:
            shown = ", ".join(repr(o) for o in options)
            raise self.fail(field, f"must be one of {shown}", value)
        return value

    def boolean(self, value: Any, field: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(field, "expected true or false", value)
        return value

    def number(self, value: Any, field: str, *, integer: bool = False, minimum: float | None = None,
               maximum: float | None = None, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(field, "expected a number", value)
        try:
            number = float(value)
        except OverflowError:  # an integer beyond the float range
            raise self.fail(field, "expected a finite number", value) from None
        if not math.isfinite(number):
            raise self.fail(field, "expected a finite number", value)
        if integer and value != int(value):
            raise self.fail(field, "expected an integer", value)
        if positive and number <= 0:
            raise self.fail(field, "must be positive", value)
        if minimum is not None and number < minimum:
            raise self.fail(field, f"must be at least {minimum:g}", value)
        if maximum is not None and number > maximum:
            raise self.fail(field, f"must be at most {maximum:g}", value)
        return number

    def vector(self, value: Any, field: str, length: int | tuple[int, ...], **checks: Any
               ) -> list[float]:
        """An array of ``length`` numbers (or of any of the lengths of a tuple)."""
        lengths = length if isinstance(length, tuple) else (length,)
        if not isinstance(value, list) or len(value) not in lengths:
            shown = " or ".join(map(str, lengths))
            raise self.fail(field, f"expected an array of {shown} numbers", value)
        return [self.number(x, f"{field}[{k}]", **checks) for k, x in enumerate(value)]

    def coordinates(self, value: Any, field: str, length: int | tuple[int, ...]) -> list[float]:
        """A position or an obstacle corner, metres, each coordinate within MAX_LENGTH."""
        return self.vector(value, field, length, minimum=-MAX_LENGTH, maximum=MAX_LENGTH)

    def obstacle(self, value: Any, field: str) -> Obstacle:
        if isinstance(value, dict) and "center" in value:
            ob = self.table(value, field, required=("center", "radius", "z"), optional=("kind",))
            z = self.coordinates(ob["z"], f"{field}.z", 2)
            if z[0] >= z[1]:
                raise self.fail(f"{field}.z", "bottom must be below top", ob["z"])
            return Cylinder(
                center=tuple(self.coordinates(ob["center"], f"{field}.center", 2)),
                radius=self.number(ob["radius"], f"{field}.radius", positive=True,
                                   maximum=MAX_LENGTH),
                z=tuple(z),
                kind=self.choice(ob.get("kind", "building"), f"{field}.kind", OBSTACLE_KINDS),
            )
        ob = self.table(value, field, required=("min", "max"), optional=("kind",))
        lo = self.coordinates(ob["min"], f"{field}.min", 3)
        hi = self.coordinates(ob["max"], f"{field}.max", 3)
        for axis, (a, b) in enumerate(zip(lo, hi)):
            if a >= b:
                raise self.fail(f"{field}", f"min[{axis}] must be below max[{axis}]", [a, b])
        return Box(
            min=tuple(lo),
            max=tuple(hi),
            kind=self.choice(ob.get("kind", "building"), f"{field}.kind", OBSTACLE_KINDS),
        )

    def grid(self, value: Any) -> Grid:
        """The ``[grid]`` table of a grid scenario."""
        g = self.table(value, "grid", required=("shape", "resolution"),
                       optional=("obstacles", "connectivity", "metric", "max_altitude",
                                 "min_altitude", "paths", "max_turn", "turn_metres"))
        shape = self.vector(g["shape"], "grid.shape", 3, integer=True, minimum=1)
        if math.prod(int(s) for s in shape) > MAX_CELLS:
            raise self.fail("grid.shape", f"at most {MAX_CELLS} cells in all", g["shape"])
        resolution = self.number(g["resolution"], "grid.resolution", minimum=MIN_RESOLUTION,
                                 maximum=MAX_LENGTH)
        connectivity = self.choice(g.get("connectivity", 26), "grid.connectivity",
                                   CONNECTIVITIES)
        obstacles = tuple(
            self.obstacle(ob, f"grid.obstacles[{k}]")
            for k, ob in enumerate(self.array(g.get("obstacles", []), "grid.obstacles"))
        )
        limits = {name: self.number(g[name], f"grid.{name}", minimum=0.0, maximum=MAX_LENGTH)
                  for name in ("max_altitude", "min_altitude") if name in g}
        if limits.get("min_altitude", 0.0) > limits.get("max_altitude", math.inf):
            raise self.fail("grid.min_altitude", "must not exceed grid.max_altitude = "
                            f"{limits['max_altitude']:g}", g["min_altitude"])
        paths = self.choice(g.get("paths", "grid"), "grid.paths", PATHS)
        return Grid(tuple(int(s) for s in shape), resolution, obstacles, connectivity,
                    paths=paths, **limits, **self.turns(g))

    def turns(self, g: dict) -> dict:
        """``grid.max_turn`` and ``grid.turn_metres``, given together or not at all."""
        given = [name for name in ("max_turn", "turn_metres") if name in g]
        if len(given) == 1:
            other = "grid.turn_metres" if given == ["max_turn"] else "grid.max_turn"
            raise self.fail(f"grid.{given[0]}", f"needs {other} too", g[given[0]])
        if not given:
            return {}
        max_turn = self.number(g["max_turn"], "grid.max_turn", minimum=0.0)
        if max_turn >= 180.0:  # no turn is sharper than 180 degrees
            raise self.fail("grid.max_turn", "must be below 180 (degrees)", g["max_turn"])
        return {"max_turn": max_turn,
                "turn_metres": self.number(g["turn_metres"], "grid.turn_metres", minimum=0.0,
                                           maximum=MAX_LENGTH)}

    def fleet(self, value: Any) -> Fleet:
        """The ``[fleet]`` table."""
        f = self.table(value, "fleet", required=("size", "speed", "cruise_limit", "hover_limit"),
                       optional=("capacity",))
        return Fleet(
            size=int(self.number(f["size"], "fleet.size", integer=True, minimum=1)),
            speed=self.number(f["speed"], "fleet.speed", positive=True),
            cruise_limit=self.number(f["cruise_limit"], "fleet.cruise_limit", positive=True),
            hover_limit=self.number(f["hover_limit"], "fleet.hover_limit", positive=True),
            capacity=(self.number(f["capacity"], "fleet.capacity", positive=True,
                                  maximum=MAX_LOAD) if "capacity" in f else None),
        )

    def uav_types(self, value: Any, centres: tuple[str, ...]) -> tuple[UavType, ...]:
        """The ``[[fleet.types]]`` array: UAV types of unique names, each stationed at known
        ``centres``; at least one UAV in all."""
        raw = self.array(value, "fleet.types")
        if not raw:
            raise self.fail("fleet.types", "at least one UAV type is needed", value)
        types: list[UavType] = []
        for k, t in enumerate(raw):
            field = f"fleet.types[{k}]"
            t = self.table(t, field, required=("name", "speed", "cruise_limit", "hover_limit",
                                               "count"),
                           optional=("capacity", *TYPE_RATES))
            name = self.name(t["name"], f"{field}.name")
            if name in [u.name for u in types]:
                raise self.fail(f"{field}.name", "duplicate UAV type name", name)
            field = f"fleet.types[{k}] ({name})"
            count = self.table(t["count"], f"{field}.count", optional=centres)
            optional = {key: self.number(t[key], f"{field}.{key}", minimum=0.0)
                        for key in TYPE_RATES if key in t}
            if "capacity" in t:
                optional["capacity"] = self.number(t["capacity"], f"{field}.capacity",
                                                   positive=True, maximum=MAX_LOAD)
            types.append(UavType(
                name=name,
                speed=self.number(t["speed"], f"{field}.speed", positive=True),
                cruise_limit=self.number(t["cruise_limit"], f"{field}.cruise_limit",
                                         positive=True),
                hover_limit=self.number(t["hover_limit"], f"{field}.hover_limit", positive=True),
                count={c: int(self.number(count[c], f"{field}.count.{_key(c)}", integer=True,
                                          minimum=0, maximum=MAX_ID))
                       for c in centres if c in count},
                **optional,
            ))
        if sum(t.size for t in types) == 0:
            raise self.fail("fleet.types", "at least one UAV must stand at a centre (every "
                            "count is 0)", [t.count for t in types])
        return tuple(types)

    def in_flight(self, value: Any, stationed: dict[tuple[str, str], int], start: float,
                  dims: int | None) -> tuple[InFlight, ...]:
        """The ``[[fleet.in_flight]]`` array: UAVs airborne at the start, each one of the UAVs
        ``stationed`` (``(centre, type) -> count``) with a position of ``dims`` coordinates
        (None: the scenario has no positions, so none may fly), a ``ready`` time at or after
        ``start`` and a battery share used in [0, 1]."""
        raw = self.array(value, "fleet.in_flight")
        if raw and dims is None:
            raise self.fail("fleet.in_flight", "UAVs in flight need positions, which a scenario "
                            "of given distances has not", value)
        centres = tuple(dict.fromkeys(c for c, _ in stationed))
        types = tuple(dict.fromkeys(t for _, t in stationed))
        out: list[InFlight] = []
        for k, u in enumerate(raw):
            field = f"fleet.in_flight[{k}]"
            u = self.table(u, field, required=("position",),
                           optional=("label", "centre", "type", "ready", "battery_used",
                                     "out_of_service"))
            label = self.name(u.get("label", f"in flight {k + 1}"), f"{field}.label")
            if label in [f.label for f in out]:
                raise self.fail(f"{field}.label", "duplicate label", label)
            centre = self._one_of(u, "centre", centres, field)
            uav_type = self._one_of(u, "type", types, field)
            taken = sum((f.centre, f.uav_type) == (centre, uav_type) for f in out)
            if taken >= stationed[centre, uav_type]:
                raise self.fail(field, f"more UAVs of type {uav_type!r} in flight home to "
                                f"{centre!r} than stand there ({stationed[centre, uav_type]})",
                                label)
            out.append(InFlight(
                label=label, centre=centre, uav_type=uav_type,
                position=np.asarray(self.vector(u["position"], f"{field}.position", dims,
                                                minimum=-MAX_LENGTH, maximum=MAX_LENGTH)),
                ready=self.number(u.get("ready", start), f"{field}.ready", minimum=start),
                battery_used=self.number(u.get("battery_used", 0.0), f"{field}.battery_used",
                                         minimum=0.0, maximum=1.0),
                out_of_service=self.boolean(u.get("out_of_service", False),
                                            f"{field}.out_of_service")))
        return tuple(out)

    def _one_of(self, table: dict[str, Any], key: str, names: tuple[str, ...], field: str) -> str:
        """``table[key]``, one of ``names``; may be left out when there is one."""
        if key not in table:
            if len(names) == 1:
                return names[0]
            raise ScenarioError(f"{self.source}: {field}.{key}: missing; the fleet has "
                                f"{len(names)} ({', '.join(names)})")
        return self.choice(table[key], f"{field}.{key}", names)

    def costs(self, value: Any) -> Costs:
        """The ``[costs]`` table."""
        names = tuple(field.name for field in dataclasses.fields(Costs))
        c = self.table(value, "costs", required=names)
        return Costs(**{k: self.number(c[k], f"costs.{k}", minimum=0.0) for k in names})

    def matrix(self, value: Any, field: str, size: int) -> np.ndarray:
        """A distance matrix: ``size`` rows of ``size`` finite numbers >= 0 (metres), zero on the
        diagonal; a nested list or an array. Returns it as float64 (size, size).

        Each entry is checked as a whole array, then the first bad one is named,
        ``distances[i][j]``."""
        rows = value.tolist() if isinstance(value, np.ndarray) else value
        if (not isinstance(rows, list) or len(rows) != size
                or not all(isinstance(row, list) and len(row) == size for row in rows)):
            raise self.fail(field, f"expected {size} rows of {size} numbers (the depot, then "
                                   f"the {size - 1} point(s) in order)", value)
        try:
            if all(type(x) in (int, float) for row in rows for x in row):
                matrix = np.array(rows, dtype=np.float64)
                if (np.isfinite(matrix).all() and (matrix >= 0).all()
                        and (np.diagonal(matrix) == 0).all()):
                    return matrix
        except OverflowError:  # an integer beyond the float range: found below
            pass
        for i, row in enumerate(rows):
            for j, x in enumerate(row):
                self.number(x, f"{field}[{i}][{j}]", minimum=0.0)
                if i == j and x != 0:
                    raise self.fail(f"{field}[{i}][{j}]", "must be 0 (a node's distance to "
                                                          "itself)", x)
        raise AssertionError("unreachable: a bad entry is named above")


def check_windows(source: str, field: str, window: list[float], tolerance: list[float]) -> None:
    """The agreed window ``[s, e]`` is ordered and lies inside the tolerance window ``[S, E]``."""
    (s, e), (S, E) = window, tolerance
    if s > e:
        raise ScenarioError(f"{source}: {field}.window: start {s:g} is after end {e:g}")
    if S > s:
        raise ScenarioError(
            f"{source}: {field}.tolerance: start {S:g} is after the window's start {s:g}"
        )
    if e > E:
        raise ScenarioError(
            f"{source}: {field}.tolerance: end {E:g} is before the window's end {e:g}"
        )


def check_placement(grid: Grid, positions: np.ndarray, labels: list[str], *, source: str = "",
                    blocked: np.ndarray | None = None) -> np.ndarray:
    """The cells of ``positions`` (metres, (m, 3)), each inside the grid and free, all reachable
    from the first (the depot).

    Args:
        grid: the map.
        positions: (m, 3) metres, the depot first.
        labels: the nodes' names in messages (``depot``, ``point 7``).
        source: where the scenario came from, the start of each message.
        blocked: the grid's :func:`~jaxga.grid.occupancy`, when already computed.

    Returns:
        (m, 3) int cells.

    Raises:
        ScenarioError: naming the first node outside the grid or in an obstacle, else the first
            that cannot be reached from the depot.
    """
    where = f"{source}: " if source else ""
    blocked = occupancy(grid) if blocked is None else blocked
    positions = np.asarray(positions, dtype=float)
    cells = []
    for label, position in zip(labels, positions):
        cell = cell_of(grid, position)
        if cell is None:
            extent = ", ".join(f"{x:g}" for x in grid.extent)
            raise ScenarioError(
                f"{where}{label}: position {position.tolist()} is outside the grid "
                f"(0 <= x, y, z < {extent} m)"
            )
        if blocked[cell]:
            raise ScenarioError(
                f"{where}{label}: position {position.tolist()} lies inside an obstacle "
                f"(cell {list(cell)} is blocked)"
            )
        centre = (cell[2] + 0.5) * grid.resolution
        if grid.max_altitude is not None and centre > grid.max_altitude:
            raise ScenarioError(
                f"{where}{label}: position {position.tolist()} lies above grid.max_altitude "
                f"{grid.max_altitude:g} m (its cell's centre is at {centre:g} m)")
        cells.append(cell)
    blocked = blocked | altitude_blocked(grid, np.asarray(cells))
    region = reachable(blocked, cells[0])
    for label, position, cell in zip(labels[1:], positions[1:], cells[1:]):
        if not region[cell]:
            raise ScenarioError(
                f"{where}{label}: position {position.tolist()} cannot be reached from the "
                "depot (obstacles" + (" or the altitude limits" if grid.max_altitude is not None
                                      or grid.min_altitude is not None else "")
                + " enclose it)"
            )
    return np.asarray(cells, dtype=int)


def _key(key: Any) -> str:
    """A table key as a message shows it: bare as in TOML, else quoted (so it stays one line)."""
    return key if isinstance(key, str) and re.fullmatch(r"[A-Za-z0-9_-]+", key) else repr(key)
