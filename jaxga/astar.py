"""3D grid A*: the distance matrix and the waypoint paths between depot and points (SPEC 2).

Moves are 26-connected (steps of 1, sqrt 2 and sqrt 3 cells) with no corner cutting: a step
is allowed only when every cell of the block its two cells span is free. A 6-connected grid
(axis steps only) is available through ``grid.connectivity = 6``. The search is A* with the 3D
octile heuristic, admissible and consistent for 26-connected moves (and for 6-connected ones,
whose true distances are never shorter). Distances are measured between cell centres, in metres.

This runs once per scenario on the CPU in NumPy and plain Python (``heapq``); the result is
cached on disk, keyed by everything that changes it, so a second run loads it instantly.
"""

from __future__ import annotations

import dataclasses
import hashlib
import heapq
import itertools
import json
import logging
import os
from pathlib import Path

import numpy as np

from .errors import ScenarioError
from .grid import Box, Grid, cell_of, occupancy
from .output import write_npz

logger = logging.getLogger(__name__)

CACHE_FORMAT = 1
SQRT2 = float(np.sqrt(2.0))
SQRT3 = float(np.sqrt(3.0))


@dataclasses.dataclass(frozen=True, eq=False)
class FlightMap:
    """Shortest flyable distances and paths between the depot and the points.

    Attributes:
        distances: (n + 1, n + 1) float64 metres; row/column 0 is the depot, then the points in
            the scenario's order. Symmetric, zero diagonal.
        cells: (n + 1, 3) int grid cells of the depot and the points.
        resolution: metres per cell.
        path_cells: (P, 3) int turning cells of all paths ``i -> j`` with ``i < j``, concatenated.
        path_offsets: (n + 1, n + 1, 2) int ``(start, length)`` of path ``i -> j`` (``i < j``)
            in ``path_cells``.
    """

    distances: np.ndarray
    cells: np.ndarray
    resolution: float
    path_cells: np.ndarray
    path_offsets: np.ndarray

    def path(self, i: int, j: int) -> np.ndarray:
        """Waypoints of the flight from node ``i`` to node ``j``: cell centres in metres, shape
        (k, 3), from ``i``'s cell to ``j``'s, listing only the cells where the direction turns."""
        if i == j:
            return (self.cells[[i]] + 0.5) * self.resolution
        lo, hi = min(i, j), max(i, j)
        start, length = self.path_offsets[lo, hi]
        cells = self.path_cells[start:start + length]
        if i > j:
            cells = cells[::-1]
        return (cells.astype(float) + 0.5) * self.resolution

    def route_path(self, nodes: list[int]) -> np.ndarray:
        """Waypoints (metres, shape (k, 3)) of a whole route given as node indices."""
        legs = [self.path(a, b) for a, b in zip(nodes[:-1], nodes[1:])]
        if not legs:
            return (self.cells[nodes[:1]] + 0.5) * self.resolution
        return np.vstack([legs[0]] + [leg[1:] for leg in legs[1:]])


def octile(delta: np.ndarray) -> np.ndarray:
    """3D octile distance in cells of cell offsets ``delta`` (..., 3): with ``a >= b >= c`` the
    sorted absolute offsets, ``sqrt(3) c + sqrt(2) (b - c) + (a - b)``."""
    s = np.sort(np.abs(np.asarray(delta, dtype=float)), axis=-1)
    c, b, a = s[..., 0], s[..., 1], s[..., 2]
    return SQRT3 * c + SQRT2 * (b - c) + (a - b)


def move_offsets(connectivity: int) -> np.ndarray:
    """Cell offsets of the allowed moves, int (26, 3) or (6, 3)."""
    all_moves = [m for m in itertools.product((-1, 0, 1), repeat=3) if any(m)]
    if connectivity == 6:
        all_moves = [m for m in all_moves if sum(map(abs, m)) == 1]
    return np.asarray(all_moves, dtype=int)


def allowed_moves(blocked: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Which moves are allowed from each cell, as a bitmask (bit k: move ``offsets[k]``).

    A move is allowed when every cell of the block spanned by its two cells is free and inside
    the grid (no corner cutting). Returns uint32 of the grid's shape; blocked cells get 0.
    """
    free = np.pad(~blocked, 1, constant_values=False)
    nx, ny, nz = blocked.shape
    mask = np.zeros(blocked.shape, dtype=np.uint32)
    for k, (dx, dy, dz) in enumerate(offsets):
        ok = ~blocked
        for ex, ey, ez in itertools.product(*[sorted({0, d}) for d in (dx, dy, dz)]):
            ok = ok & free[1 + ex:1 + ex + nx, 1 + ey:1 + ey + ny, 1 + ez:1 + ez + nz]
        mask |= ok.astype(np.uint32) << np.uint32(k)
    return mask


def _astar(source: int, target: int, masks: list[int], moves: dict[int, tuple], h: list[float]
           ) -> dict[int, int] | None:
    """A* from flat cell ``source`` to ``target``; returns the parent links, None if unreachable.

    Ties in f are broken towards the smaller heuristic (the deeper node), which keeps the
    search on one of the many equally short paths of an open grid instead of flooding them.
    """
    g = {source: 0.0}
    parent = {source: -1}
    heap = [(h[source], h[source], source)]
    closed = set()
    while heap:
        _, _, u = heapq.heappop(heap)
        if u == target:
            return parent
        if u in closed:
            continue
        closed.add(u)
        gu = g[u]
        for offset, step in moves[masks[u]]:
            v = u + offset
            gv = gu + step
            if gv < g.get(v, np.inf):
                g[v] = gv
                parent[v] = u
                hv = h[v]
                heapq.heappush(heap, (gv + hv, hv, v))
    return None


def compute_flight_map(grid: Grid, positions: np.ndarray, labels: list[str] | None = None
                       ) -> FlightMap:
    """Shortest paths between every pair of ``positions`` (metres, shape (m, 3)) on ``grid``.

    Raises:
        ScenarioError: a position is outside the grid, blocked, or unreachable from another;
            the message names it by ``labels`` (default ``node k``).
    """
    m = len(positions)
    labels = labels or [f"node {k}" for k in range(m)]
    blocked = occupancy(grid)
    cells = []
    for label, p in zip(labels, positions):
        cell = cell_of(grid, p)
        if cell is None or blocked[cell]:
            raise ScenarioError(f"{label}: position {list(map(float, p))} is not a free grid cell")
        cells.append(cell)
    cells_arr = np.asarray(cells, dtype=int)

    offsets = move_offsets(grid.connectivity)
    nx, ny, nz = grid.shape
    strides = np.array([ny * nz, nz, 1])
    flat_offsets = (offsets @ strides).tolist()
    steps = [(1.0, SQRT2, SQRT3)[int(np.abs(o).sum()) - 1] for o in offsets]
    masks_arr = allowed_moves(blocked, offsets)
    moves = {
        mask: tuple((flat_offsets[k], steps[k]) for k in range(len(offsets)) if mask >> k & 1)
        for mask in np.unique(masks_arr).tolist()
    }
    masks = masks_arr.ravel().tolist()
    flat = (cells_arr @ strides).tolist()
    coords = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1)

    distances = np.zeros((m, m))
    path_offsets = np.zeros((m, m, 2), dtype=np.int64)
    pieces: list[np.ndarray] = []
    total = 0
    for j in range(1, m):
        h = octile(coords - cells_arr[j]).ravel().tolist()
        for i in range(j):
            parent = _astar(flat[i], flat[j], masks, moves, h)
            if parent is None:
                raise ScenarioError(f"{labels[j]} cannot be reached from {labels[i]}")
            chain = [flat[j]]
            while chain[-1] != flat[i]:
                chain.append(parent[chain[-1]])
            path = np.stack(np.unravel_index(np.asarray(chain[::-1]), grid.shape), -1)
            distances[i, j] = distances[j, i] = _path_length(path) * grid.resolution
            turns = _turning_cells(path)
            pieces.append(turns)
            path_offsets[i, j] = (total, len(turns))
            total += len(turns)
    return FlightMap(
        distances=distances,
        cells=cells_arr,
        resolution=grid.resolution,
        path_cells=np.concatenate(pieces) if pieces else np.zeros((0, 3), dtype=int),
        path_offsets=path_offsets,
    )


def _path_length(path: np.ndarray) -> float:
    """Length in cells of a cell path (k, 3), summed by step kind so that it is exact and
    independent of the order of the steps."""
    kinds = np.abs(np.diff(path, axis=0)).sum(axis=1)
    return float(np.sum(kinds == 1) + SQRT2 * np.sum(kinds == 2) + SQRT3 * np.sum(kinds == 3))


def _turning_cells(path: np.ndarray) -> np.ndarray:
    """The cells of a path (k, 3) where its direction changes, with both ends."""
    if len(path) <= 2:
        return path
    direction = np.diff(path, axis=0)
    turn = np.any(direction[1:] != direction[:-1], axis=1)
    keep = np.concatenate([[True], turn, [True]])
    return path[keep]


def cache_dir() -> Path:
    """Where cached flight maps live: ``$JAXGA_CACHE_DIR``, else ``$XDG_CACHE_HOME/jaxga``,
    else ``~/.cache/jaxga``."""
    if os.environ.get("JAXGA_CACHE_DIR"):
        return Path(os.environ["JAXGA_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "jaxga"


def cache_key(grid: Grid, positions: np.ndarray) -> str:
    """Hash of everything that changes a flight map: the grid, its obstacles, the resolution,
    the connectivity and the cells of the nodes (positions within one cell share a result)."""
    cells = [cell_of(grid, p) for p in positions]
    obstacles = [
        ["box", ob.min, ob.max] if isinstance(ob, Box) else ["cylinder", ob.center, ob.radius, ob.z]
        for ob in grid.obstacles
    ]
    record = [CACHE_FORMAT, grid.shape, grid.resolution, grid.connectivity, obstacles, cells]
    return hashlib.sha256(json.dumps(record).encode()).hexdigest()[:40]


def flight_map(scenario, *, use_cache: bool = True) -> FlightMap:
    """The :class:`FlightMap` of a scenario's depot and points, from the cache when possible.

    Args:
        scenario: a :class:`jaxga.scenario.Scenario`.
        use_cache: read and write the on-disk cache (see :func:`cache_dir`).
    """
    positions = scenario.node_positions
    path = cache_dir() / f"flightmap-{cache_key(scenario.grid, positions)}.npz"
    if use_cache and path.is_file():
        try:
            with np.load(path, allow_pickle=False) as data:
                return FlightMap(
                    distances=data["distances"],
                    cells=data["cells"],
                    resolution=float(data["resolution"]),
                    path_cells=data["path_cells"],
                    path_offsets=data["path_offsets"],
                )
        except (OSError, KeyError, ValueError) as exc:
            logger.warning("ignoring unreadable cache file %s: %s", path, exc)
    labels = ["depot"] + [f"point {int(i)}" for i in scenario.ids]
    result = compute_flight_map(scenario.grid, positions, labels)
    if use_cache:
        _save_atomically(path, result)
    return result


def _save_atomically(path: Path, result: FlightMap) -> None:
    """Write the cache file atomically; a cache that cannot be written is only logged."""
    try:
        write_npz(path, dict(distances=result.distances, cells=result.cells,
                             resolution=np.float64(result.resolution),
                             path_cells=result.path_cells, path_offsets=result.path_offsets))
    except OSError as exc:
        logger.warning("could not write cache file %s: %s", path, exc)
