"""Distances between the depot and the points: shortest flyable paths on the 3D grid (one
Dijkstra search per source), with their waypoint paths and an on-disk cache (docs/model.md).

Moves are 26-connected (steps of 1, sqrt 2 and sqrt 3 cells) with no corner cutting: a step
is allowed only when every cell of the block its two cells span is free. A 6-connected grid
(axis steps only) is available through ``grid.connectivity = 6``. Distances are measured between
cell centres, in metres.

One multi-target search per source replaces a search per pair: the allowed moves form a sparse
graph over the cells, and ``scipy.sparse.csgraph.dijkstra`` grows the shortest-path tree of
every node but the last (node ``i``'s tree gives its paths to all ``j > i``; the matrix is
symmetric). Each distance is then recounted from its path's steps (axis, face- and
space-diagonal), so it is exact, symmetric and independent of the order of the steps; the 3D
octile distance remains the closed form on an open grid. Of the equally short paths between two
nodes, the tree keeps the first one the search settles, so the turns a path makes (and the
metres of sharp turns, :mod:`jaxga.turns`) may depend on the order of the nodes, which fixes
which of two nodes roots the search. The searches cover only :func:`search_box`, the part of
the grid that can matter (not the empty sky above the roofs).

This runs once per scenario on the CPU (NumPy and SciPy); the result is cached on disk, keyed
by everything that changes it, so a second run loads it instantly.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import logging
import os
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .grid import Grid, altitude_blocked, cell_of, obstacle_table, occupancy
from .output import write_npz
from .smoothing import smoothed
from .turns import sharp_turns
from .validate import check_placement

logger = logging.getLogger(__name__)

CACHE_FORMAT = 2
SQRT2 = float(np.sqrt(2.0))
SQRT3 = float(np.sqrt(3.0))
# Sources searched per csgraph call: each holds an (N,) float64 distance and int32 predecessor
# row, about 6 MB on the 100 x 100 x 50 factory grid.
SOURCES_PER_CALL = 8


@dataclasses.dataclass(frozen=True, eq=False)
class FlightMap:
    """Shortest flyable distances and paths between the depot and the points.

    A scenario without a grid (docs/scenarios.md: Euclidean or given distances) has no cells:
    its flights are straight legs between ``positions``, or have no waypoints without them.

    Attributes:
        distances: (N, N) float64 metres, N = n + 1: row/column 0 is the depot, then the
            points in the scenario's order (then, with several centres, the other centres:
            :meth:`jaxga.Scenario.centre_node`). Zero diagonal; symmetric on a grid. With
            ``grid.max_turn``, each leg's length plus its sharp turns' metres
            (:mod:`jaxga.turns`).
        cells: (N, 3) int grid cells of the matrix's nodes; None without a grid.
        resolution: metres per cell; None without a grid.
        path_cells: (P, 3) int16 (int32 on grids of 2**15 cells or more along an axis) turning
            cells of all paths ``i -> j`` with ``i < j``, concatenated; None without a grid.
        path_offsets: (N, N, 2) int ``(start, length)`` of path ``i -> j`` (``i < j``)
            in ``path_cells``; None without a grid.
        positions: without a grid, the (N, d) metres positions of the matrix's nodes, or
            None; None on a grid.
    """

    distances: np.ndarray
    cells: np.ndarray | None = None
    resolution: float | None = None
    path_cells: np.ndarray | None = None
    path_offsets: np.ndarray | None = None
    positions: np.ndarray | None = None

    def path(self, i: int, j: int) -> np.ndarray:
        """Waypoints of the flight from node ``i`` to node ``j``, metres, shape (k, d): on a
        grid, cell centres from ``i``'s cell to ``j``'s, listing only the cells where the
        direction turns; without one, the two positions (none when there are no positions)."""
        if i == j or self.cells is None:
            return self._points([i] if i == j else [i, j])
        lo, hi = min(i, j), max(i, j)
        start, length = self.path_offsets[lo, hi]
        cells = self.path_cells[start:start + length]
        if i > j:
            cells = cells[::-1]
        return (cells.astype(float) + 0.5) * self.resolution

    def route_path(self, nodes: list[int]) -> np.ndarray:
        """Waypoints (metres, shape (k, d)) of a whole route given as node indices."""
        legs = [self.path(a, b) for a, b in zip(nodes[:-1], nodes[1:])]
        if not legs:
            return self._points(nodes[:1])
        return np.vstack([legs[0]] + [leg[1:] for leg in legs[1:]])

    def _points(self, nodes: list[int]) -> np.ndarray:
        """Where the ``nodes`` are, metres, (len(nodes), d); (0, 3) with neither grid nor
        positions."""
        if self.cells is not None:
            return (self.cells[nodes] + 0.5) * self.resolution
        if self.positions is not None:
            return self.positions[nodes]
        return np.zeros((0, 3))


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


def move_graph(blocked: np.ndarray, offsets: np.ndarray) -> csr_matrix:
    """The allowed moves as a sparse graph over the flat (C-order) cells of the grid.

    Args:
        blocked: bool grid of shape (nx, ny, nz).
        offsets: (K, 3) int move offsets (:func:`move_offsets`).

    Returns:
        (N, N) CSR matrix, N = nx ny nz; entry (u, v) is the length in cells (1, sqrt 2 or
        sqrt 3) of the allowed move from cell u to cell v. Blocked cells have no edges.
    """
    masks = allowed_moves(blocked, offsets).ravel()
    allowed = ((masks[:, None] >> np.arange(len(offsets), dtype=np.uint32)) & 1) == 1  # (N, K)
    strides = np.array([blocked.shape[1] * blocked.shape[2], blocked.shape[2], 1])
    # Row-major selection from (N, K) keeps each cell's edges together, as CSR stores them.
    cols = (np.arange(masks.size, dtype=np.int32)[:, None]
            + (offsets @ strides).astype(np.int32))[allowed]
    lengths = np.sqrt(np.abs(offsets).sum(axis=1).astype(float))
    weights = np.broadcast_to(lengths, allowed.shape)[allowed]
    indptr = np.concatenate([[0], np.cumsum(allowed.sum(axis=1))]).astype(np.int32)
    return csr_matrix((weights, cols, indptr), shape=(masks.size, masks.size))


def search_box(blocked: np.ndarray, cells: np.ndarray) -> tuple[slice, slice, slice]:
    """The part of the grid the searches need: the nodes' bounding box, widened on each axis
    to where the grid stops changing.

    Beyond that box the grid only repeats its last slab (empty sky above the roofs, open ground
    past the last building), so clamping a path's coordinates into the box keeps every cell and
    every block it spans free and never lengthens a step: the shortest paths inside the box are
    shortest paths of the whole grid.

    Args:
        blocked: bool grid of shape (nx, ny, nz).
        cells: (m, 3) int cells of the nodes.

    Returns:
        One slice per axis, x then y then z (each one found on the grid already cut to the
        slices before it).
    """
    box = []
    for axis in range(3):
        view = blocked[tuple(box)]
        other = tuple(a for a in range(3) if a != axis)
        changes = np.flatnonzero(np.diff(view, axis=axis).any(axis=other))  # slab k+1 != slab k
        lo, hi = cells[:, axis].min(), cells[:, axis].max()
        if len(changes):
            lo, hi = min(lo, changes[0]), max(hi, changes[-1] + 1)
        box.append(slice(int(lo), int(hi) + 1))
    return tuple(box)  # type: ignore[return-value]


def compute_flight_map(grid: Grid, positions: np.ndarray, labels: list[str] | None = None
                       ) -> FlightMap:
    """Shortest paths between every pair of ``positions`` (metres, shape (m, 3)) on ``grid``.

    Raises:
        ScenarioError: a position is outside the grid, blocked, or unreachable from the first
            (:func:`jaxga.validate.check_placement`); the message names it by ``labels``
            (default ``depot``, then ``node k``).
    """
    m = len(positions)
    labels = labels or ["depot"] + [f"node {k}" for k in range(1, m)]
    blocked = occupancy(grid)
    cells = check_placement(grid, positions, labels, blocked=blocked)
    blocked |= altitude_blocked(grid, cells)
    cell_type = cell_dtype(grid)
    distances = np.zeros((m, m))
    path_offsets = np.zeros((m, m, 2), dtype=np.int64)
    pieces: list[np.ndarray] = []
    total = 0
    for i, row, turns, lengths in shortest_paths(grid, blocked, cells, range(m - 1),
                                                 later_only=True):
        distances[i, i + 1:] = distances[i + 1:, i] = row
        starts = total + np.concatenate([[0], np.cumsum(lengths)[:-1]])
        path_offsets[i, i + 1:] = np.stack([starts, lengths], axis=-1)
        pieces.append(turns.astype(cell_type))
        total += len(turns)
    path_cells = np.concatenate(pieces or [np.zeros((0, 3), dtype=cell_type)])
    if grid.paths == "smooth":
        distances, path_cells, path_offsets = smoothed(blocked, path_cells, path_offsets,
                                                       grid.resolution)
    if grid.max_turn is not None:
        distances = distances + grid.turn_metres * sharp_turns(path_cells, path_offsets,
                                                               grid.max_turn)
    return FlightMap(
        distances=distances,
        cells=cells,
        resolution=grid.resolution,
        path_cells=path_cells,
        path_offsets=path_offsets,
    )


def cell_dtype(grid: Grid):
    """The integer type of a grid's path cells: int16 where every axis fits it."""
    return np.int16 if max(grid.shape) <= np.iinfo(np.int16).max else np.int32


def shortest_paths(grid: Grid, blocked: np.ndarray, cells: np.ndarray, sources,
                   later_only: bool = False
                   ) -> Iterator[tuple[int, np.ndarray, np.ndarray, np.ndarray]]:
    """Shortest paths on ``grid`` (its cells ``blocked``, altitude closures included) from
    each node index of ``sources`` to every node of ``cells`` ((m, 3) int), or with
    ``later_only`` to the nodes after it: yields ``(i, metres (T,), turning cells (P, 3)
    of the paths, source to target, one after another, their counts (T,))``."""
    box = search_box(blocked, cells)
    origin = np.array([axis.start for axis in box])
    searched = blocked[box]
    flat = np.ravel_multi_index((cells - origin).T, searched.shape)
    graph = move_graph(searched, move_offsets(grid.connectivity))
    sources = np.asarray(list(sources), dtype=int)
    for k, predecessors in _shortest_path_trees(graph, flat[sources]):
        i = int(sources[k])
        targets = flat[i + 1:] if later_only else flat
        steps, turns, lengths = _tree_paths(predecessors, flat[i], targets, searched.shape)
        metres = (steps[:, 0] + SQRT2 * steps[:, 1] + SQRT3 * steps[:, 2]) * grid.resolution
        yield i, metres, turns + origin, lengths


def _shortest_path_trees(graph: csr_matrix, sources: np.ndarray
                         ) -> Iterator[tuple[int, np.ndarray]]:
    """Yield ``(k, predecessors)`` for each flat cell ``sources[k]``: the (N,) int32 parent of
    every cell in a shortest-path tree rooted there (negative at the root and unreached cells).

    Sources are searched :data:`SOURCES_PER_CALL` at a time, which bounds the memory.
    """
    for first in range(0, len(sources), SOURCES_PER_CALL):
        chunk = sources[first:first + SOURCES_PER_CALL]
        _, predecessors = dijkstra(graph, indices=chunk, return_predecessors=True)
        for k, row in enumerate(predecessors):
            yield first + k, row


def _tree_paths(predecessors: np.ndarray, source: int, targets: np.ndarray,
                shape: tuple[int, int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paths from ``source`` to each of ``targets`` (flat cells, (T,)) in a shortest-path
    tree, all walked back at once.

    Args:
        predecessors: (N,) int parent of each cell in the tree rooted at ``source``; every
            target must be in the tree.
        source: flat cell of the root.
        targets: (T,) flat cells.
        shape: the grid's shape.

    Returns:
        ``steps``: (T, 3) int number of axis, face-diagonal and space-diagonal steps of each
        path; ``turns``: (P, 3) int turning cells of the paths, source to target, path after
        path (both ends included; one cell where a target shares the source's cell);
        ``lengths``: (T,) int number of turning cells of each path.
    """
    chain = [targets]
    while (chain[-1] != source).any():
        at = chain[-1]
        chain.append(np.where(at == source, at, predecessors[at]))
    # (L + 1, T, 3) cells, source first; a shorter path waits at the source before it leaves.
    cells = np.stack(np.unravel_index(np.stack(chain[::-1]), shape), axis=-1)
    moves = np.diff(cells, axis=0)  # (L, T, 3), zero while waiting
    kinds = np.abs(moves).sum(axis=-1)
    steps = np.stack([(kinds == k).sum(axis=0) for k in (1, 2, 3)], axis=-1)
    still = np.zeros((1,) + moves.shape[1:], dtype=moves.dtype)
    padded = np.concatenate([still, moves, still])
    turn = np.any(padded[:-1] != padded[1:], axis=-1)  # (L + 1, T): the move changes here
    turn[-1] = True
    target_index, position = np.nonzero(turn.T)
    return steps, cells[position, target_index], turn.sum(axis=0)


def cache_dir() -> Path:
    """Where cached flight maps live: ``$JAXGA_CACHE_DIR``, else ``$XDG_CACHE_HOME/jaxga``,
    else ``~/.cache/jaxga``."""
    if os.environ.get("JAXGA_CACHE_DIR"):
        return Path(os.environ["JAXGA_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "jaxga"


def cache_key(grid: Grid, positions: np.ndarray) -> str:
    """Hash of everything that changes a flight map: the grid, its obstacles, the resolution,
    the connectivity, the altitude limits, the kind of paths and their turn costs, and the
    cells of the nodes (positions within one cell share a result)."""
    cells = [cell_of(grid, p) for p in positions]
    # An obstacle's kind blocks the same cells, so it does not count.
    obstacles = [{k: v for k, v in obstacle_table(ob).items() if k != "kind"}
                 for ob in grid.obstacles]
    record = [CACHE_FORMAT, grid.shape, grid.resolution, grid.connectivity, obstacles, cells]
    if (grid.max_altitude, grid.min_altitude, grid.paths) != (None, None, "grid"):
        record.append([grid.max_altitude, grid.min_altitude, grid.paths])  # older keys kept
    if grid.max_turn is not None:
        record.append({"max_turn": grid.max_turn, "turn_metres": grid.turn_metres})
    return hashlib.sha256(json.dumps(record).encode()).hexdigest()[:40]


def flight_map(scenario, *, use_cache: bool = True,
               compute: Callable[[], FlightMap | None] | None = None) -> FlightMap:
    """The :class:`FlightMap` of a scenario's depot and points, from the cache when possible.

    A scenario without a grid needs no search and no cache: its matrix is the given one, or the
    Euclidean distances between its positions (float64), and its legs are straight.

    Args:
        scenario: a :class:`jaxga.Scenario`.
        use_cache: read and write the on-disk cache (see :func:`cache_dir`).
        compute: where the cache has no map, a quicker way to it (None where it has none:
            the map is computed in full; :func:`jaxga.remap.updated_flight_map`).
    """
    if scenario.grid is None:
        return straight_flight_map(scenario.node_positions, scenario.distances)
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
    result = (None if compute is None else compute()) or compute_flight_map(
        scenario.grid, positions, scenario.node_labels)
    if use_cache:
        _save_atomically(path, result)
    return result


def straight_flight_map(positions: np.ndarray | None, distances: np.ndarray | None = None
                        ) -> FlightMap:
    """The :class:`FlightMap` of nodes without a grid: straight legs between ``positions``
    ((m, d) metres, or None), at ``distances`` ((m, m) metres; default the Euclidean distances
    between the positions)."""
    if distances is None:
        delta = positions[:, None, :] - positions[None, :, :]
        distances = np.sqrt((delta**2).sum(axis=-1))
    return FlightMap(distances=np.asarray(distances, dtype=np.float64), positions=positions)


def _save_atomically(path: Path, result: FlightMap) -> None:
    """Write the cache file atomically; a cache that cannot be written is only logged."""
    try:
        write_npz(path, dict(distances=result.distances, cells=result.cells,
                             resolution=np.float64(result.resolution),
                             path_cells=result.path_cells, path_offsets=result.path_offsets))
    except OSError as exc:
        logger.warning("could not write cache file %s: %s", path, exc)
