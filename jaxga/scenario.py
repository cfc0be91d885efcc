"""Scenarios: the factory, the fleet, the costs and the inspection points (SPEC sections 1, 9).

A scenario is read from a TOML file (by path, or by the name of a shipped scenario such as
``factory20``) and validated once, here, at the boundary: every later stage may assume a
well-formed problem. Every error names the file, the field and the offending value.

Units are metres, seconds and yuan throughout.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.resources
import json
import math
import re
import reprlib
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ScenarioError
from .grid import Box, Cylinder, Grid, Obstacle, cell_of, occupancy, reachable
from .params import POLICIES

OBSTACLE_KINDS = ("building", "no_fly")
CONNECTIVITIES = (26, 6)
# Bounds that keep every later stage in range.
MAX_CELLS = 2**24  # the occupancy grid and the A* tables grow with it (factory20: 500 000 cells)
MAX_LENGTH = 1e9  # metres, for coordinates and radii: in cells (/ MIN_RESOLUTION) still finite
MIN_RESOLUTION = 1e-6
MAX_ID = 2**31 - 1  # ids are read as floats (exact below 2**53) into int64 arrays


@dataclasses.dataclass(frozen=True)
class Fleet:
    """At most ``size`` identical UAVs flying at ``speed`` m/s with battery limits ``cruise_limit``
    (alpha, seconds of flight) and ``hover_limit`` (delta, seconds of hover)."""

    size: int
    speed: float
    cruise_limit: float
    hover_limit: float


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
        grid: the factory map.
        depot: depot position, metres, shape (3,).
        fleet: UAV count, speed and battery limits.
        costs: cost rates.
        policy: timing policy, ``"wait"``, ``"no_wait"`` or ``"flexible"`` (SPEC 3).
        ids: point ids in file order, shape (n,) int; the depot is id 0.
        positions: point positions, metres, shape (n, 3).
        windows: agreed windows ``[s, e]``, seconds, shape (n, 2).
        tolerances: maximum tolerance windows ``[S, E]``, seconds, shape (n, 2).
        service: inspection times ``A``, seconds, shape (n,).
        source: where the scenario came from (a path or ``"<memory>"``), for messages.
    """

    name: str
    grid: Grid
    depot: np.ndarray
    fleet: Fleet
    costs: Costs
    policy: str
    ids: np.ndarray
    positions: np.ndarray
    windows: np.ndarray
    tolerances: np.ndarray
    service: np.ndarray
    source: str = "<memory>"

    @property
    def n(self) -> int:
        """Number of inspection points (the depot excluded)."""
        return int(self.ids.shape[0])

    @property
    def node_ids(self) -> np.ndarray:
        """Ids of the distance matrix's rows: the depot 0, then the points in file order."""
        return np.concatenate([[0], self.ids]).astype(int)

    @property
    def node_positions(self) -> np.ndarray:
        """Positions of the depot and the points, metres, shape (n + 1, 3)."""
        return np.vstack([self.depot[None, :], self.positions])

    def fingerprint(self) -> str:
        """A hex digest of everything in the scenario, for reproducibility records."""
        return hashlib.sha256(json.dumps(self.to_document(), sort_keys=True).encode()).hexdigest()

    def to_document(self) -> dict[str, Any]:
        """The scenario as a TOML-shaped dictionary (the inverse of :func:`scenario_from_document`)."""
        obstacles = []
        for ob in self.grid.obstacles:
            if isinstance(ob, Box):
                obstacles.append({"min": list(ob.min), "max": list(ob.max), "kind": ob.kind})
            else:
                obstacles.append(
                    {"center": list(ob.center), "radius": ob.radius, "z": list(ob.z), "kind": ob.kind}
                )
        return {
            "name": self.name,
            "grid": {
                "shape": list(self.grid.shape),
                "resolution": self.grid.resolution,
                "connectivity": self.grid.connectivity,
                "obstacles": obstacles,
            },
            "depot": {"position": self.depot.tolist()},
            "fleet": dataclasses.asdict(self.fleet),
            "costs": dataclasses.asdict(self.costs),
            "timing": {"policy": self.policy},
            "points": [
                {
                    "id": int(i),
                    "position": p.tolist(),
                    "window": w.tolist(),
                    "tolerance": t.tolist(),
                    "service": float(a),
                }
                for i, p, w, t, a in zip(
                    self.ids, self.positions, self.windows, self.tolerances, self.service
                )
            ],
        }


def shipped_scenarios() -> list[str]:
    """Names of the scenarios shipped with the package, sorted."""
    root = importlib.resources.files("jaxga.scenarios")
    return sorted(p.name[: -len(".toml")] for p in root.iterdir() if p.name.endswith(".toml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a scenario.

    Args:
        name_or_path: a path to a TOML file, or the name of a shipped scenario
            (see :func:`shipped_scenarios`), e.g. ``"factory20"``.

    Returns:
        The validated :class:`Scenario`.

    Raises:
        ScenarioError: the file is missing, not TOML, or any field is invalid.

    Examples:
        >>> s = load_scenario("factory20-open")
        >>> s.n, s.fleet.size, s.policy
        (20, 5, 'wait')
    """
    path = Path(name_or_path)
    if not _is_file(path):
        shipped = importlib.resources.files("jaxga.scenarios").joinpath(f"{name_or_path}.toml")
        if _is_file(shipped):
            path, source = shipped, str(name_or_path)
        else:
            raise ScenarioError(
                f"scenario {str(name_or_path)!r}: no such file, and no shipped scenario of that "
                f"name (shipped: {', '.join(shipped_scenarios())})"
            )
    else:
        source = str(path)
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{source}: not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: not valid TOML: arrays or tables nested too deeply") from None
    return scenario_from_document(document, source=source)


def _is_file(path) -> bool:
    """Whether ``path`` is a file; False also for a name the OS refuses to look up (too long)."""
    try:
        return path.is_file()
    except OSError:
        return False


def scenario_from_document(document: dict[str, Any], *, source: str = "<memory>") -> Scenario:
    """Validate a TOML-shaped dictionary (SPEC 9) and build the :class:`Scenario`.

    Raises:
        ScenarioError: naming ``source``, the field and the value of the first problem found.
    """
    v = _Validator(source)
    top = v.table(document, "", required=("grid", "depot", "fleet", "costs", "points"),
                  optional=("name", "timing"))
    name = v.string(top.get("name", Path(source).stem), "name")

    g = v.table(top["grid"], "grid", required=("shape", "resolution"),
                optional=("obstacles", "connectivity"))
    shape = v.vector(g["shape"], "grid.shape", 3, integer=True, minimum=1)
    if math.prod(int(s) for s in shape) > MAX_CELLS:
        raise v.fail("grid.shape", f"at most {MAX_CELLS} cells in all", g["shape"])
    resolution = v.number(g["resolution"], "grid.resolution", minimum=MIN_RESOLUTION,
                          maximum=MAX_LENGTH)
    connectivity = v.choice(g.get("connectivity", 26), "grid.connectivity", CONNECTIVITIES)
    obstacles = tuple(
        v.obstacle(ob, f"grid.obstacles[{k}]")
        for k, ob in enumerate(v.array(g.get("obstacles", []), "grid.obstacles"))
    )
    grid = Grid(tuple(int(s) for s in shape), resolution, obstacles, connectivity)

    d = v.table(top["depot"], "depot", required=("position",))
    depot = np.asarray(v.coordinates(d["position"], "depot.position", 3), dtype=float)

    f = v.table(top["fleet"], "fleet", required=("size", "speed", "cruise_limit", "hover_limit"))
    fleet = Fleet(
        size=int(v.number(f["size"], "fleet.size", integer=True, minimum=1)),
        speed=v.number(f["speed"], "fleet.speed", positive=True),
        cruise_limit=v.number(f["cruise_limit"], "fleet.cruise_limit", positive=True),
        hover_limit=v.number(f["hover_limit"], "fleet.hover_limit", positive=True),
    )

    cost_fields = [fl.name for fl in dataclasses.fields(Costs)]
    c = v.table(top["costs"], "costs", required=tuple(cost_fields))
    costs = Costs(**{k: v.number(c[k], f"costs.{k}", minimum=0.0) for k in cost_fields})

    t = v.table(top.get("timing", {}), "timing", optional=("policy",))
    policy = v.choice(t.get("policy", "wait"), "timing.policy", POLICIES)

    raw_points = v.array(top["points"], "points")
    if not raw_points:
        raise ScenarioError(f"{source}: points: at least one inspection point is needed")
    ids, positions, windows, tolerances, service = [], [], [], [], []
    seen: dict[int, int] = {}
    for k, p in enumerate(raw_points):
        field = f"points[{k}]"
        p = v.table(p, field, required=("id", "position", "window", "service"),
                    optional=("tolerance",))
        pid = int(v.number(p["id"], f"{field}.id", integer=True, minimum=1, maximum=MAX_ID))
        if pid in seen:
            raise ScenarioError(
                f"{source}: {field}.id: duplicate id {pid} (also points[{seen[pid]}])"
            )
        seen[pid] = k
        field = f"points[{k}] (id {pid})"
        window = v.vector(p["window"], f"{field}.window", 2, minimum=0.0)
        tolerance = v.vector(p.get("tolerance", window), f"{field}.tolerance", 2, minimum=0.0)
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
        ids.append(pid)
        positions.append(v.coordinates(p["position"], f"{field}.position", 3))
        windows.append(window)
        tolerances.append(tolerance)
        service.append(v.number(p["service"], f"{field}.service", minimum=0.0))

    scenario = Scenario(
        name=name,
        grid=grid,
        depot=depot,
        fleet=fleet,
        costs=costs,
        policy=policy,
        ids=np.asarray(ids, dtype=int),
        positions=np.asarray(positions, dtype=float),
        windows=np.asarray(windows, dtype=float),
        tolerances=np.asarray(tolerances, dtype=float),
        service=np.asarray(service, dtype=float),
        source=source,
    )
    _check_placement(scenario)
    return scenario


def _check_placement(scenario: Scenario) -> None:
    """Every point and the depot lie inside the grid, in free cells, all in one connected region."""
    grid, source = scenario.grid, scenario.source
    blocked = occupancy(grid)
    labels = ["depot"] + [f"point {int(i)}" for i in scenario.ids]
    cells = []
    for label, position in zip(labels, scenario.node_positions):
        cell = cell_of(grid, position)
        if cell is None:
            extent = ", ".join(f"{x:g}" for x in grid.extent)
            raise ScenarioError(
                f"{source}: {label}: position {position.tolist()} is outside the grid "
                f"(0 <= x, y, z < {extent} m)"
            )
        if blocked[cell]:
            raise ScenarioError(
                f"{source}: {label}: position {position.tolist()} lies inside an obstacle "
                f"(cell {list(cell)} is blocked)"
            )
        cells.append(cell)
    region = reachable(blocked, cells[0])
    for label, position, cell in zip(labels[1:], scenario.node_positions[1:], cells[1:]):
        if not region[cell]:
            raise ScenarioError(
                f"{source}: {label}: position {position.tolist()} cannot be reached from the "
                "depot (obstacles enclose it)"
            )


class _Validator:
    """Checks of TOML values that raise :class:`ScenarioError` naming the source and field."""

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

    def choice(self, value: Any, field: str, options: tuple[Any, ...]) -> Any:
        if isinstance(value, bool) or value not in options:
            shown = ", ".join(repr(o) for o in options)
            raise self.fail(field, f"must be one of {shown}", value)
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

    def vector(self, value: Any, field: str, length: int, **checks: Any) -> list[float]:
        if not isinstance(value, list) or len(value) != length:
            raise self.fail(field, f"expected an array of {length} numbers", value)
        return [self.number(x, f"{field}[{k}]", **checks) for k, x in enumerate(value)]

    def coordinates(self, value: Any, field: str, length: int) -> list[float]:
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


def _key(key: Any) -> str:
    """A table key as a message shows it: bare as in TOML, else quoted (so it stays one line)."""
    return key if isinstance(key, str) and re.fullmatch(r"[A-Za-z0-9_-]+", key) else repr(key)
