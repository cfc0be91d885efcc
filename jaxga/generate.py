"""Random but realistic factory scenarios, each with a known feasible plan (issue 8).

A generated scenario looks like the shipped ``factory20``: a 100 x 100 x 50 m map at 1 m (by
default) with a few halls (boxes), one or two stacks or tanks (vertical cylinders) and one or
two no-fly zones (full-height boxes); a depot on the ground near a corner; inspection points on
the ground, beside walls, above roofs and around stacks; inspection times of 30-60 s as in the
paper; and the paper's fleet and cost rates (Table 3). Every number is drawn from the seed, so a
seed gives the same document on every machine. The map has a random stream of its own: one seed
gives the same factory whatever the number of points.

Free space is connected by construction: every obstacle stands on the ground, keeps a gap of a
few cells to the grid's border, to the depot and to every other obstacle's footprint, so the
ground floor, the top layer and every column between them join up.

The windows are satisfiable by construction. The points are split into routes by an angular
sweep around the depot (random route sizes, cut shorter where the battery needs it); each route
is ordered by nearest neighbour on the A* distances and flown as a no-wait schedule: take off
at a random ``t0`` and start every inspection on arrival ``a``. Each agreed window ``[s, e]`` is
placed around ``a`` with random slack of at least a second (whole seconds, ``s < a < e``), and
the tolerance window around the agreed one (equal to it for a share of hard points). The plan
is then feasible, with no window penalty, under every policy of SPEC 3:

- ``no_wait``: the planned take-off puts every start in its agreed window, so the optimal
  take-off does too.
- ``flexible``: the planned starts cost nothing, so the optimal ones cost nothing.
- ``wait``: the take-off ``max(0, s_1 - t_01)`` is at most ``t0``; by induction each start
  ``b_k = max(arrival, s_k)`` lies in ``[s_k, a_k]``, inside the agreed window.

Hover waiting, under ``wait`` and in the earliest optimal ``flexible`` schedule, adds up to at
most ``a_1 - s_1`` seconds per route (the first point's early slack), and the route sizes are
chosen so that the battery holds with that much waiting on top of the inspections.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .distances import flight_map
from .errors import ParameterError
from .grid import Box, Cylinder, Grid, Obstacle, occupancy, reachable
from .output import write_text
from .params import POLICIES
from .scenario_io import scenario_from_document
from .scenario_io import to_toml

# Table 3 of the paper, as in factory20.
PAPER_COSTS = {"fixed": 100.0, "flight_per_m": 0.002, "hover_per_s": 0.001,
               "early_per_s": 0.167, "late_per_s": 16.7}
# Where inspection points stand, and how often.
SITES = ("ground", "wall", "roof", "stack")
SITE_SHARES = (0.35, 0.35, 0.15, 0.15)
# Obstacle sizes as shares of the grid's cells along an axis (low, high).
HALL_SIDE, HALL_HEIGHT = (0.10, 0.25), (0.24, 0.50)
STACK_RADIUS, STACK_HEIGHT = (0.02, 0.04), (0.50, 0.90)
NO_FLY_SIDE = (0.06, 0.12)
DEPOT_OFFSET = (0.03, 0.10)  # from the corner's two walls
GROUND_HEIGHT = 0.06  # ground points fly below this share of the grid's height
PLACEMENT_TRIES = 50  # per obstacle; one that finds no room is left out
POINT_TRIES = 200  # per point, on average, before the grid counts as full


@dataclasses.dataclass(frozen=True)
class Options:
    """What a generated scenario may look like. A range ``(low, high)`` includes both ends;
    each value is drawn uniformly from it.

    Attributes:
        shape: cells along x, y, z (at least 20, 20, 5).
        resolution: metres per cell.
        halls, stacks, no_fly: how many buildings, cylinders and no-fly zones to place
            (fewer when the map has no room left).
        route_size: points per route of the known plan (cut shorter where the battery needs).
        service: inspection seconds per point (whole seconds).
        early_slack, late_slack: seconds between the planned start and the agreed window's
            start and end (at least 1).
        tolerance: seconds the tolerance window extends the agreed one on each side.
        hard_share: share of points whose tolerance window is the agreed window.
        takeoff: seconds; take-off time of each route of the known plan.
        spare_uavs: UAVs in the fleet beyond the known plan's routes.
        speed: m/s; cruise_limit, hover_limit: the battery's seconds of flight and of hover
            (alpha and delta; the paper's Table 3 by default).
        policy: the scenario's timing policy (the known plan is feasible under all three).
        name: the scenario's name (default ``factory{points}-s{seed}``).
    """

    shape: tuple[int, int, int] = (100, 100, 50)
    resolution: float = 1.0
    halls: tuple[int, int] = (3, 6)
    stacks: tuple[int, int] = (1, 2)
    no_fly: tuple[int, int] = (1, 2)
    route_size: tuple[int, int] = (4, 8)
    service: tuple[int, int] = (30, 60)
    early_slack: tuple[float, float] = (15.0, 100.0)
    late_slack: tuple[float, float] = (15.0, 100.0)
    tolerance: tuple[float, float] = (20.0, 60.0)
    hard_share: float = 0.1
    takeoff: tuple[float, float] = (0.0, 120.0)
    spare_uavs: tuple[int, int] = (0, 2)
    speed: float = 0.8
    cruise_limit: float = 2700.0
    hover_limit: float = 3600.0
    policy: str = "wait"
    name: str | None = None


class Generated(NamedTuple):
    """A generated scenario: ``document`` (SPEC 9, as :meth:`Scenario.to_document` gives it)
    and ``plan``, the known feasible routes by point id, depot left out."""

    document: dict[str, Any]
    plan: list[list[int]]


def generate(points: int, seed: int, **options: Any) -> Generated:
    """A random factory scenario with ``points`` inspection points and a known feasible plan.

    Computes the scenario's A* distances once (through :func:`jaxga.flight_map`, so they land
    in the on-disk cache and evaluating the scenario later is instant).

    Args:
        points: number of inspection points, >= 1.
        seed: non-negative integer; the same seed and options give the same document.
        **options: fields of :class:`Options` (``shape=(40, 40, 20)``, ``route_size=(3, 6)``).

    Returns:
        ``(document, plan)``: the document loads with :func:`jaxga.scenario_io.scenario_from_document`;
        the plan is feasible under the policies ``wait``, ``no_wait`` and ``flexible``.

    Raises:
        ParameterError: an unknown option, a value out of range, or points that do not fit.

    Examples:
        >>> from jaxga.scenario_io import scenario_from_document
        >>> document, plan = generate(6, seed=1, shape=(30, 30, 10))
        >>> scenario = scenario_from_document(document)
        >>> scenario.n, sorted(i for route in plan for i in route) == list(range(1, 7))
        (6, True)
    """
    opts = _options(points, seed, options)
    map_rng, point_rng, plan_rng, window_rng = (
        np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4))
    depot, obstacles = _draw_map(map_rng, opts)
    grid = Grid(opts.shape, opts.resolution, tuple(_in_metres(ob, opts.resolution)
                                                   for ob in obstacles))
    region = reachable(occupancy(grid), depot)
    cells = _draw_points(point_rng, points, depot, obstacles, region)
    service = point_rng.integers(opts.service[0], opts.service[1] + 1, size=points).astype(float)

    depot_m = _centre(depot, opts.resolution)
    positions = [_centre(c, opts.resolution) for c in cells]
    # A draft with empty windows: the distances depend on the map and the positions alone.
    draft = _document(opts, points, seed, grid, depot_m, positions, service,
                      windows=np.zeros((points, 2)), tolerances=np.zeros((points, 2)),
                      fleet=points)
    scenario = scenario_from_document(draft, source="<generate>")
    distances = flight_map(scenario).distances
    max_wait = opts.early_slack[1] + 1.0  # the window start is floored to a whole second
    routes = _sweep_routes(plan_rng, scenario.node_positions, distances, service, opts,
                           max_wait)
    arrivals = np.zeros(points)
    for route in routes:
        takeoff = float(np.round(plan_rng.uniform(*opts.takeoff)))
        arrivals[np.asarray(route) - 1] = _arrivals(route, takeoff, distances, service,
                                                    opts.speed)
    windows, tolerances = _windows(window_rng, arrivals, opts)
    fleet = len(routes) + int(plan_rng.integers(opts.spare_uavs[0], opts.spare_uavs[1] + 1))
    document = _document(opts, points, seed, grid, depot_m, positions, service, windows,
                         tolerances, fleet)
    return Generated(scenario_from_document(document, source="<generate>").to_document(),
                     [[int(i) for i in route] for route in routes])


def format_routes(plan: Sequence[Sequence[int]]) -> str:
    """A plan in the command-line form of ``jaxga evaluate --routes``.

    Examples:
        >>> format_routes([[3, 7], [1, 2]])
        '0-3-7-0;0-1-2-0'
    """
    return ";".join("-".join(str(i) for i in (0, *route, 0)) for route in plan)


def scenario_text(document: dict[str, Any], plan: Sequence[Sequence[int]], *,
                  comments: Sequence[str] = ()) -> str:
    """The TOML file of a generated scenario: ``comments`` (e.g. the command that made it),
    then the known feasible plan, as leading comments, then the document."""
    return to_toml(document, comments=(
        *comments,
        "A random factory scenario (jaxga.generate); its windows are built around this plan,",
        "which is feasible under the policies wait, no_wait and flexible:",
        f"known feasible plan: {format_routes(plan)}",
    ))


def write_scenario(path: str | Path, document: dict[str, Any], plan: Sequence[Sequence[int]],
                   *, comments: Sequence[str] = ()) -> Path:
    """Write :func:`scenario_text` to ``path`` atomically (creating its folder); returns it."""
    return write_text(path, scenario_text(document, plan, comments=comments))


def _options(points: Any, seed: Any, options: dict[str, Any]) -> Options:
    """The validated options of one call (ranges as tuples)."""
    def fail(name: str, why: str, value: Any) -> ParameterError:
        return ParameterError(f"generate: {name}: {why} (got {value!r})")

    if isinstance(points, bool) or not isinstance(points, int) or points < 1:
        raise fail("points", "expected an integer >= 1", points)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise fail("seed", "expected a non-negative integer", seed)
    fields = {f.name: f for f in dataclasses.fields(Options)}
    for name in options:
        if name not in fields:
            raise fail(name, f"unknown option (known: {', '.join(fields)})", options[name])
    values = {name: tuple(v) if isinstance(v, list) else v for name, v in options.items()}
    opts = Options(**values)

    shape = opts.shape
    if (not isinstance(shape, tuple) or len(shape) != 3
            or not all(isinstance(c, int) and not isinstance(c, bool) for c in shape)
            or min(shape[:2]) < 20 or shape[2] < 5):
        raise fail("shape", "expected 3 integers, at least (20, 20, 5)", shape)
    for name in ("resolution", "speed", "cruise_limit", "hover_limit"):
        value = getattr(opts, name)
        if not _is_number(value) or not 0 < value < math.inf:
            raise fail(name, "expected a positive number", value)
    minimum = {"halls": 0, "stacks": 0, "no_fly": 0, "route_size": 1, "service": 0,
               "early_slack": 1, "late_slack": 1, "tolerance": 0, "takeoff": 0, "spare_uavs": 0}
    integer = {"halls", "stacks", "no_fly", "route_size", "service", "spare_uavs"}
    for name, low in minimum.items():
        value = getattr(opts, name)
        if (not isinstance(value, tuple) or len(value) != 2
                or not all(_is_number(v) and (name not in integer or isinstance(v, int))
                           for v in value)
                or not low <= value[0] <= value[1] or not math.isfinite(value[1])):
            kind = "integers" if name in integer else "numbers"
            raise fail(name, f"expected a range (low, high) of {kind}, {low} <= low <= high", value)
    if not _is_number(opts.hard_share) or not 0 <= opts.hard_share <= 1:
        raise fail("hard_share", "expected a number in [0, 1]", opts.hard_share)
    if opts.policy not in POLICIES:
        raise fail("policy", f"must be one of {', '.join(POLICIES)}", opts.policy)
    if opts.name is not None and (not isinstance(opts.name, str) or not opts.name):
        raise fail("name", "expected a non-empty string", opts.name)
    return opts


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _draw_map(rng: np.random.Generator, opts: Options
              ) -> tuple[tuple[int, int, int], list[Obstacle]]:
    """The depot's cell and the obstacles, in cell units (resolution 1, origin at cell 0).

    Halls first, then stacks, then no-fly zones; each footprint keeps ``gap`` cells to the
    border, to the depot's pad and to every other footprint.
    """
    nx, ny, nz = opts.shape
    gap = max(2, round(0.03 * min(nx, ny)))
    corner = int(rng.integers(4))
    dx, dy = (int(rng.integers(max(1, round(DEPOT_OFFSET[0] * n)), round(DEPOT_OFFSET[1] * n) + 1))
              for n in (nx, ny))
    depot = (dx if corner % 2 == 0 else nx - 1 - dx, dy if corner < 2 else ny - 1 - dy, 0)
    taken = [(depot[0] - gap, depot[1] - gap, depot[0] + 1 + gap, depot[1] + 1 + gap)]
    draws = [
        (opts.halls, lambda: _draw_box(rng, opts.shape, gap, HALL_SIDE, HALL_HEIGHT, "building")),
        (opts.stacks, lambda: _draw_stack(rng, opts.shape, gap)),
        (opts.no_fly, lambda: _draw_box(rng, opts.shape, gap, NO_FLY_SIDE, None, "no_fly")),
    ]
    obstacles: list[Obstacle] = []
    for (low, high), draw in draws:
        for _ in range(int(rng.integers(low, high + 1))):
            for _ in range(PLACEMENT_TRIES):
                ob = draw()
                rect = _footprint(ob)
                if all(_apart(rect, other, gap) for other in taken):
                    obstacles.append(ob)
                    taken.append(rect)
                    break
    return depot, obstacles


def _cells(rng: np.random.Generator, share: tuple[float, float], n: int) -> int:
    """A length in cells, drawn between ``share`` of ``n`` cells (at least 1)."""
    low = max(1, round(share[0] * n))
    return int(rng.integers(low, max(low, round(share[1] * n)) + 1))


def _draw_box(rng: np.random.Generator, shape: tuple[int, int, int], gap: int,
              side: tuple[float, float], height: tuple[float, float] | None, kind: str) -> Box:
    """A box on the ground, in cells, ``gap`` cells inside the border; full height when
    ``height`` is None."""
    nx, ny, nz = shape
    w, d = _cells(rng, side, nx), _cells(rng, side, ny)
    h = nz if height is None else _cells(rng, height, nz)
    x, y = int(rng.integers(gap, nx - gap - w + 1)), int(rng.integers(gap, ny - gap - d + 1))
    return Box(min=(x, y, 0), max=(x + w, y + d, h), kind=kind)


def _draw_stack(rng: np.random.Generator, shape: tuple[int, int, int], gap: int) -> Cylinder:
    """A chimney or tank on the ground, in cells: an integer centre, a radius in half cells."""
    nx, ny, nz = shape
    radius = max(1.0, round(2 * rng.uniform(*STACK_RADIUS) * min(nx, ny)) / 2)
    reach = math.ceil(radius) + gap
    x, y = int(rng.integers(reach, nx - reach)), int(rng.integers(reach, ny - reach))
    return Cylinder(center=(x, y), radius=radius, z=(0, _cells(rng, STACK_HEIGHT, nz)))


def _footprint(ob: Obstacle) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)``: the cells an obstacle may block on the ground, x0 <= x < x1."""
    if isinstance(ob, Box):
        return ob.min[0], ob.min[1], ob.max[0], ob.max[1]
    (x, y), r = ob.center, ob.radius
    return math.floor(x - r), math.floor(y - r), math.ceil(x + r), math.ceil(y + r)


def _apart(a: tuple[int, ...], b: tuple[int, ...], gap: int) -> bool:
    """Whether two footprints leave at least ``gap`` free cells between them along x or y."""
    return a[0] >= b[2] + gap or b[0] >= a[2] + gap or a[1] >= b[3] + gap or b[1] >= a[3] + gap


def _in_metres(ob: Obstacle, resolution: float) -> Obstacle:
    """An obstacle given in cells, in metres."""
    def scale(cells):
        return tuple(float(c * resolution) for c in cells)

    if isinstance(ob, Box):
        return Box(min=scale(ob.min), max=scale(ob.max), kind=ob.kind)
    return Cylinder(center=scale(ob.center), radius=float(ob.radius * resolution),
                    z=scale(ob.z), kind=ob.kind)


def _centre(cell: tuple[int, int, int], resolution: float) -> list[float]:
    """The centre of a cell, metres (3,): safely inside the cell whatever the resolution."""
    return [(c + 0.5) * resolution for c in cell]


def _draw_points(rng: np.random.Generator, n: int, depot: tuple[int, int, int],
                 obstacles: list[Obstacle], region: np.ndarray) -> list[tuple[int, int, int]]:
    """``n`` distinct cells in ``region`` (free cells reachable from the depot, bool of the
    grid's shape), none the depot's: each beside a wall, above a roof, around a stack or low
    over the ground, as :data:`SITE_SHARES` says.

    Raises:
        ParameterError: the grid has no room for ``n`` such points.
    """
    room = int(region.sum()) - 1  # the depot's cell is taken
    if n > room:
        raise ParameterError(f"generate: points: no room for {n} inspection points on a grid "
                             f"with {room} free cells besides the depot's")
    halls = [ob for ob in obstacles if isinstance(ob, Box) and ob.kind == "building"]
    stacks = [ob for ob in obstacles if isinstance(ob, Cylinder)]
    used, cells = {depot}, []
    for _ in range(POINT_TRIES * n):
        site = SITES[int(rng.choice(len(SITES), p=SITE_SHARES))]
        if site in ("wall", "roof") and halls:
            hall = halls[int(rng.integers(len(halls)))]
            cell = _wall_site(rng, hall) if site == "wall" else _roof_site(rng, hall)
        elif site == "stack" and stacks:
            cell = _stack_site(rng, stacks[int(rng.integers(len(stacks)))])
        else:
            cell = _ground_site(rng, region.shape)
        inside = all(0 <= c < s for c, s in zip(cell, region.shape))
        if inside and region[cell] and cell not in used:
            used.add(cell)
            cells.append(cell)
            if len(cells) == n:
                return cells
    raise ParameterError(f"generate: points: found room for only {len(cells)} of {n} inspection "
                         f"points in {POINT_TRIES * n} tries; use a larger grid")


def _ground_site(rng: np.random.Generator, shape: tuple[int, int, int]) -> tuple[int, int, int]:
    """A cell low over the ground anywhere on the map."""
    low = max(1, round(GROUND_HEIGHT * shape[2]))
    return int(rng.integers(shape[0])), int(rng.integers(shape[1])), int(rng.integers(low))


def _wall_site(rng: np.random.Generator, hall: Box) -> tuple[int, int, int]:
    """A cell one or two cells off one of a hall's four walls, below its roof."""
    lo, hi = hall.min, hall.max
    cell = [int(rng.integers(lo[0], hi[0])), int(rng.integers(lo[1], hi[1])),
            int(rng.integers(min(1, hi[2] - 1), hi[2]))]
    axis, off = int(rng.integers(2)), int(rng.integers(1, 3))
    cell[axis] = lo[axis] - off if rng.integers(2) == 0 else hi[axis] - 1 + off
    return tuple(cell)  # type: ignore[return-value]


def _roof_site(rng: np.random.Generator, hall: Box) -> tuple[int, int, int]:
    """A cell up to two cells above a hall's roof."""
    lo, hi = hall.min, hall.max
    return (int(rng.integers(lo[0], hi[0])), int(rng.integers(lo[1], hi[1])),
            int(hi[2] + rng.integers(3)))


def _stack_site(rng: np.random.Generator, stack: Cylinder) -> tuple[int, int, int]:
    """A cell one to two and a half cells off a stack's side, up to two cells above its top."""
    angle = rng.uniform(0.0, 2 * np.pi)
    distance = stack.radius + rng.uniform(1.0, 2.5)
    x, y = (c + distance * f(angle) for c, f in zip(stack.center, (np.cos, np.sin)))
    return math.floor(x), math.floor(y), int(rng.integers(stack.z[1] + 2))


def _document(opts: Options, points: int, seed: int, grid: Grid, depot: list[float],
              positions: list[list[float]], service: np.ndarray, windows: np.ndarray,
              tolerances: np.ndarray, fleet: int) -> dict[str, Any]:
    """The scenario document (SPEC 9); windows and tolerances (n, 2) seconds."""
    obstacles = []
    for ob in grid.obstacles:
        if isinstance(ob, Box):
            obstacles.append({"min": list(ob.min), "max": list(ob.max), "kind": ob.kind})
        else:
            obstacles.append({"center": list(ob.center), "radius": ob.radius, "z": list(ob.z),
                              "kind": ob.kind})
    return {
        "name": opts.name or f"factory{points}-s{seed}",
        "grid": {"shape": list(grid.shape), "resolution": float(grid.resolution),
                 "connectivity": 26, "obstacles": obstacles},
        "depot": {"position": depot},
        "fleet": {"size": fleet, "speed": float(opts.speed),
                  "cruise_limit": float(opts.cruise_limit),
                  "hover_limit": float(opts.hover_limit)},
        "costs": dict(PAPER_COSTS),
        "timing": {"policy": opts.policy},
        "points": [
            {"id": k + 1, "position": positions[k], "window": windows[k].tolist(),
             "tolerance": tolerances[k].tolist(), "service": float(service[k])}
            for k in range(points)
        ],
    }


def _sweep_order(depot: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Point indices (0-based) by angle around the depot in the x-y plane, starting after the
    widest empty angle, so that no group of neighbours is split by where the sweep starts."""
    angles = np.arctan2(positions[:, 1] - depot[1], positions[:, 0] - depot[0])
    order = np.argsort(angles, kind="stable")
    gaps = np.diff(np.concatenate([angles[order], angles[order[:1]] + 2 * np.pi]))
    return np.roll(order, -(int(np.argmax(gaps)) + 1))


def _nearest_neighbour(points: Sequence[int], distances: np.ndarray) -> list[int]:
    """``points`` (matrix indices, 1..n) in nearest-neighbour order from the depot;
    ``distances`` (n + 1, n + 1) metres."""
    left, route, here = list(points), [], 0
    while left:
        here = left.pop(int(np.argmin(distances[here, left])))
        route.append(here)
    return route


def _battery_bound(route: Sequence[int], distances: np.ndarray, service: np.ndarray,
                   opts: Options, max_wait: float) -> float:
    """The route's battery fraction with ``max_wait`` seconds of hover waiting added: an upper
    bound under every policy (``service`` (n,) seconds, ``distances`` (n + 1, n + 1) metres)."""
    stops = [0, *route, 0]
    flight_s = distances[stops[:-1], stops[1:]].sum() / opts.speed
    hover_s = service[np.asarray(route) - 1].sum() + max_wait
    return flight_s / opts.cruise_limit + hover_s / opts.hover_limit


def _sweep_routes(rng: np.random.Generator, nodes: np.ndarray, distances: np.ndarray,
                  service: np.ndarray, opts: Options, max_wait: float) -> list[list[int]]:
    """The known plan's routes (matrix indices 1..n): consecutive groups of the angular sweep,
    of random size, each cut shorter until the battery holds, in nearest-neighbour order.

    Args:
        nodes: (n + 1, 3) metres, the depot first.
        distances: (n + 1, n + 1) metres.
        service: (n,) seconds.
        opts: the route sizes (``route_size``), the speed and the battery.
        max_wait: seconds of hover waiting the battery must allow on each route.

    Raises:
        ParameterError: a point too far for one battery charge even alone.
    """
    rest = list(_sweep_order(nodes[0], nodes[1:]) + 1)
    routes = []
    while rest:
        size = min(len(rest), int(rng.integers(opts.route_size[0], opts.route_size[1] + 1)))
        route = _nearest_neighbour(rest[:size], distances)
        while _battery_bound(route, distances, service, opts, max_wait) > 1.0:
            if size == 1:
                raise ParameterError(f"generate: point {route[0]} is out of one battery's reach "
                                     "(raise cruise_limit or hover_limit)")
            size -= 1
            route = _nearest_neighbour(rest[:size], distances)
        routes.append(route)
        rest = rest[size:]
    return routes


def _arrivals(route: Sequence[int], takeoff: float, distances: np.ndarray, service: np.ndarray,
              speed: float) -> np.ndarray:
    """Arrival times (m,) seconds at a route's points when it takes off at ``takeoff`` seconds
    and starts every inspection on arrival (``speed`` m/s)."""
    stops = [0, *route]
    travel = distances[stops[:-1], stops[1:]] / speed
    served = np.concatenate([[0.0], np.cumsum(service[np.asarray(route) - 1])[:-1]])
    return takeoff + np.cumsum(travel) + served


def _windows(rng: np.random.Generator, arrivals: np.ndarray, opts: Options
             ) -> tuple[np.ndarray, np.ndarray]:
    """Agreed and tolerance windows, each (n, 2) whole seconds, around planned arrivals (n,)
    seconds: ``s <= a - early``, ``e >= a + late``, the tolerance ``tolerance`` seconds wider on
    each side (not at all for a ``hard_share`` of the points), nothing below 0."""
    n = len(arrivals)
    start = np.maximum(0.0, np.floor(arrivals - rng.uniform(*opts.early_slack, n)))
    end = np.ceil(arrivals + rng.uniform(*opts.late_slack, n))
    soft = rng.uniform(size=n) >= opts.hard_share
    margin = np.round(rng.uniform(*opts.tolerance, (2, n))) * soft
    windows = np.stack([start, end], axis=1)
    tolerances = np.stack([np.maximum(0.0, start - margin[0]), end + margin[1]], axis=1)
    return windows, tolerances
