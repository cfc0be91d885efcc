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


@dataclasses.dataclass(frozen=True)
class Grid:
    """The 3D occupancy grid: ``shape`` cells of ``resolution`` metres along x, y, z."""

    shape: tuple[int, int, int]
    resolution: float
    obstacles: tuple[Obstacle, ...] = ()
    connectivity: int = 26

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
