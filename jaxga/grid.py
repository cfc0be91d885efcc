"""The factory map as a 3D occupancy grid (docs/model.md, docs/scenarios.md).

A position ``p`` (metres) lies in cell ``floor(p / resolution)``. A box blocks every cell it
overlaps (``floor(min / r) .. ceil(max / r) - 1`` on each axis); a vertical cylinder blocks every
cell whose footprint square meets the open disk and whose height range meets ``[z0, z1)``.
Buildings and no-fly zones both block flight; the kind is kept for the maps.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import ndimage

from .errors import ScenarioError


@dataclasses.dataclass(frozen=True)
class Box:
    """An axis-aligned box obstacle, metres; ``min`` inclusive, ``max`` exclusive."""

    min: tuple[float, float, float]
    max: tuple[float, float, float]
    kind: str = "building"


@dataclasses.dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder obstacle (a stack, a tank): centre (x, y) and radius in metres,
    spanning heights ``z = (z0, z1)``, ``z0`` inclusive and ``z1`` exclusive."""

    center: tuple[float, float]
    radius: float
    z: tuple[float, float]
    kind: str = "building"


Obstacle = Box | Cylinder


def obstacle_table(ob: Obstacle) -> dict:
    """An obstacle as its table in a scenario document (``[[grid.obstacles]]``)."""
    if isinstance(ob, Box):
        return {"min": list(ob.min), "max": list(ob.max), "kind": ob.kind}
    return {"center": list(ob.center), "radius": ob.radius, "z": list(ob.z), "kind": ob.kind}


PATHS = ("grid", "smooth")


@dataclasses.dataclass(frozen=True)
class Grid:
    """The 3D occupancy grid: ``shape`` cells of ``resolution`` metres along x, y, z.

    ``max_altitude`` and ``min_altitude`` (metres, None: no limit) confine flight to the cells
    whose centres lie between them, except that a UAV climbs and descends straight above the
    depot and each point (:func:`altitude_blocked`). ``paths``: ``grid`` (shortest paths of
    grid moves) or ``smooth`` (those paths shortened by line-of-sight shortcuts).
    ``max_turn`` (degrees, None: none) and ``turn_metres``: each turn of a path sharper than
    ``max_turn`` costs ``turn_metres`` metres of flight (:mod:`jaxga.turns`).
    """

    shape: tuple[int, int, int]
    resolution: float
    obstacles: tuple[Obstacle, ...] = ()
    connectivity: int = 26
    max_altitude: float | None = None
    min_altitude: float | None = None
    paths: str = "grid"
    max_turn: float | None = None
    turn_metres: float | None = None

    def __post_init__(self):
        if (self.max_turn is None) != (self.turn_metres is None):
            raise ScenarioError("grid: max_turn and turn_metres go together (got max_turn="
                                f"{self.max_turn!r}, turn_metres={self.turn_metres!r})")

    @property
    def extent(self) -> tuple[float, float, float]:
        """Size of the grid in metres along x, y, z."""
        return tuple(n * self.resolution for n in self.shape)  # type: ignore[return-value]


def occupancy(grid: Grid) -> np.ndarray:
    """Blocked cells of the grid.

    Returns:
        bool array of shape ``grid.shape``; True where an obstacle overlaps the cell.
    """
    blocked = np.zeros(grid.shape, dtype=bool)
    r = grid.resolution
    for ob in grid.obstacles:
        if isinstance(ob, Box):
            lo = [max(0, int(np.floor(a / r))) for a in ob.min]
            # Clamped at 0 too: a negative slice end would count from the far side.
            hi = [min(n, max(0, int(np.ceil(b / r)))) for b, n in zip(ob.max, grid.shape)]
            blocked[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = True
        else:
            cx, cy = ob.center
            x0 = np.arange(grid.shape[0]) * r
            y0 = np.arange(grid.shape[1]) * r
            gap_x = np.maximum.reduce([x0 - cx, np.zeros_like(x0), cx - (x0 + r)])
            gap_y = np.maximum.reduce([y0 - cy, np.zeros_like(y0), cy - (y0 + r)])
            disk = gap_x[:, None] ** 2 + gap_y[None, :] ** 2 < ob.radius**2
            z_lo = max(0, int(np.floor(ob.z[0] / r)))
            z_hi = min(grid.shape[2], max(0, int(np.ceil(ob.z[1] / r))))
            blocked[:, :, z_lo:z_hi] |= disk[:, :, None]
    return blocked


def altitude_blocked(grid: Grid, node_cells: np.ndarray) -> np.ndarray:
    """Cells closed by the altitude limits, as a bool array of the grid's shape: those whose
    centre lies above ``max_altitude``, and those whose centre lies below ``min_altitude``
    except the column above each node's cell (``node_cells`` (m, 3)) up to the first cell
    at or above it, where a UAV takes off, lands or comes down to inspect."""
    centre = (np.arange(grid.shape[2]) + 0.5) * grid.resolution
    closed = np.zeros(grid.shape[2], dtype=bool)
    if grid.max_altitude is not None:
        closed |= centre > grid.max_altitude
    low = np.zeros(grid.shape[2], dtype=bool)
    if grid.min_altitude is not None:
        low = centre < grid.min_altitude
    blocked = np.broadcast_to(closed | low, grid.shape).copy()
    top = int(np.argmin(low)) if not low.all() else grid.shape[2]
    for x, y, z in np.asarray(node_cells):
        blocked[x, y, z:top + 1] = closed[z:top + 1]
    return blocked


def cell_of(grid: Grid, position: np.ndarray) -> tuple[int, int, int] | None:
    """The cell holding ``position`` (metres, shape (3,)), or None outside the grid."""
    cell = np.floor(np.asarray(position, dtype=float) / grid.resolution).astype(int)
    if np.any(cell < 0) or np.any(cell >= np.asarray(grid.shape)):
        return None
    return tuple(int(c) for c in cell)  # type: ignore[return-value]


def reachable(blocked: np.ndarray, start: tuple[int, int, int]) -> np.ndarray:
    """Free cells connected to ``start``, as a bool array of the grid's shape.

    With no corner cutting, a diagonal step needs its whole block free, so it can always be
    replaced by axis steps: the regions of the 26-connected and the 6-connected graphs are the
    same, and 6-connected labelling decides reachability for both.
    """
    labels, _ = ndimage.label(~blocked, structure=ndimage.generate_binary_structure(3, 1))
    return labels == labels[start]
