"""The generated factory's layout: the depot, the halls, stacks and no-fly zones, and the
inspection points beside them. Everything is drawn in cell units (resolution 1, origin at cell
0) and turned into metres by :func:`in_metres` and :func:`cell_centre`.

Free space is connected by construction: every obstacle stands on the ground, keeps a gap of a
few cells to the grid's border, to the depot and to every other obstacle's footprint, so the
ground floor, the top layer and every column between them join up.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..grid import Box, Cylinder, Obstacle
from .options import Options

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


def draw_map(rng: np.random.Generator, opts: Options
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


def _length_in_cells(rng: np.random.Generator, share: tuple[float, float], n: int) -> int:
    """A length in cells, drawn between ``share`` of ``n`` cells (at least 1)."""
    low = max(1, round(share[0] * n))
    return int(rng.integers(low, max(low, round(share[1] * n)) + 1))


def _draw_box(rng: np.random.Generator, shape: tuple[int, int, int], gap: int,
              side: tuple[float, float], height: tuple[float, float] | None, kind: str) -> Box:
    """A box on the ground, in cells, ``gap`` cells inside the border; full height when
    ``height`` is None."""
    nx, ny, nz = shape
    w, d = _length_in_cells(rng, side, nx), _length_in_cells(rng, side, ny)
    h = nz if height is None else _length_in_cells(rng, height, nz)
    x, y = int(rng.integers(gap, nx - gap - w + 1)), int(rng.integers(gap, ny - gap - d + 1))
    return Box(min=(x, y, 0), max=(x + w, y + d, h), kind=kind)


def _draw_stack(rng: np.random.Generator, shape: tuple[int, int, int], gap: int) -> Cylinder:
    """A chimney or tank on the ground, in cells: an integer centre, a radius in half cells."""
    nx, ny, nz = shape
    radius = max(1.0, round(2 * rng.uniform(*STACK_RADIUS) * min(nx, ny)) / 2)
    reach = math.ceil(radius) + gap
    x, y = int(rng.integers(reach, nx - reach)), int(rng.integers(reach, ny - reach))
    return Cylinder(center=(x, y), radius=radius,
                    z=(0, _length_in_cells(rng, STACK_HEIGHT, nz)))


def _footprint(ob: Obstacle) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)``: the cells an obstacle may block on the ground, x0 <= x < x1."""
    if isinstance(ob, Box):
        return ob.min[0], ob.min[1], ob.max[0], ob.max[1]
    (x, y), r = ob.center, ob.radius
    return math.floor(x - r), math.floor(y - r), math.ceil(x + r), math.ceil(y + r)


def _apart(a: tuple[int, ...], b: tuple[int, ...], gap: int) -> bool:
    """Whether two footprints leave at least ``gap`` free cells between them along x or y."""
    return a[0] >= b[2] + gap or b[0] >= a[2] + gap or a[1] >= b[3] + gap or b[1] >= a[3] + gap


def in_metres(ob: Obstacle, resolution: float) -> Obstacle:
    """An obstacle given in cells, in metres."""
    def scale(cells):
        return tuple(float(c * resolution) for c in cells)

    if isinstance(ob, Box):
        return Box(min=scale(ob.min), max=scale(ob.max), kind=ob.kind)
    return Cylinder(center=scale(ob.center), radius=float(ob.radius * resolution),
                    z=scale(ob.z), kind=ob.kind)


def cell_centre(cell: tuple[int, int, int], resolution: float) -> list[float]:
    """The centre of a cell, metres (3,): safely inside the cell whatever the resolution."""
    return [(c + 0.5) * resolution for c in cell]


def draw_points(rng: np.random.Generator, n: int, depot: tuple[int, int, int],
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
