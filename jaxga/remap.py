"""The distances of a map that gained obstacles, from the map before (docs/replan.md).

New obstacles only take moves away, so a shortest path of the former map that enters none of
the newly blocked cells is still a shortest path, of the same length. A search from either
end gives a pair's path (one Dijkstra search per node, as
:func:`jaxga.distances.compute_flight_map` does), so only an end of each path that does is
searched again (the nodes of most such paths first), with the nodes the former map has no
cell for; every other pair keeps its former path and distance. Smooth paths, the cost of sharp turns and the altitude
limits (whose climb columns follow the nodes) depend on more than a path's cells: those maps
are computed afresh.
"""

from __future__ import annotations

import numpy as np

from .distances import FlightMap, cell_dtype, shortest_paths
from .grid import Grid, occupancy
from .validate import check_placement


def updated_flight_map(previous: FlightMap, grid: Grid, positions: np.ndarray,
                       labels: list[str]) -> FlightMap | None:
    """The :class:`FlightMap` of ``positions`` (metres, (m, 3)) on ``grid``, the map of
    ``previous`` with obstacles added; None where it must be computed afresh (see the
    module docstring, or a previous map without a grid).

    Raises:
        ScenarioError: a position is outside the grid, blocked, or unreachable.
    """
    if (previous.cells is None or grid.paths != "grid" or grid.max_turn is not None
            or grid.min_altitude is not None or grid.max_altitude is not None):
        return None
    blocked = occupancy(grid)
    cells = check_placement(grid, positions, labels, blocked=blocked)
    former = {tuple(c): k for k, c in enumerate(previous.cells.tolist())}
    old_of = np.array([former.get(tuple(c), -1) for c in cells.tolist()])
    known = np.flatnonzero(old_of >= 0)
    broken = np.zeros((len(cells),) * 2, bool)
    broken[np.ix_(known, known)] = _paths_entering(previous, blocked)[np.ix_(old_of[known],
                                                                            old_of[known])]
    again = sorted(set(np.flatnonzero(old_of < 0).tolist()) | _cover(broken))

    m = len(cells)
    distances = np.zeros((m, m))
    paths: dict[tuple[int, int], np.ndarray] = {}
    for i, row, turns, lengths in shortest_paths(grid, blocked, cells, again):
        distances[i] = distances[:, i] = row
        for j, path in enumerate(np.split(turns, np.cumsum(lengths)[:-1])):
            # of two searched ends the first's tree, as a fresh computation keeps it
            paths.setdefault((min(i, j), max(i, j)), path if i < j else path[::-1])
    for i in range(m):
        for j in range(i + 1, m):
            if (i, j) not in paths:  # neither end searched again: the former path stands
                a, b = old_of[i], old_of[j]
                distances[i, j] = distances[j, i] = previous.distances[a, b]
                paths[i, j] = previous.path(a, b) / previous.resolution - 0.5
    return _assembled(distances, cells, grid, paths)


def _cover(pairs: np.ndarray) -> set[int]:
    """Nodes that hold an end of every pair of ``pairs`` ((m, m) bool, symmetric): greedily,
    the node of most pairs left first (a search from either end gives a pair's path)."""
    left, chosen = pairs.copy(), set()
    while left.any():
        k = int(np.argmax(left.sum(axis=1)))
        chosen.add(k)
        left[k, :] = left[:, k] = False
    return chosen


def _assembled(distances, cells, grid: Grid, paths) -> FlightMap:
    """A :class:`FlightMap` of the paths ``(i, j) -> turning cells`` for every ``i < j``."""
    m, cell_type = len(cells), cell_dtype(grid)
    path_offsets = np.zeros((m, m, 2), dtype=np.int64)
    pieces, total = [], 0
    for i in range(m):
        for j in range(i + 1, m):
            path = np.rint(paths[i, j]).astype(cell_type)
            path_offsets[i, j] = (total, len(path))
            pieces.append(path)
            total += len(path)
    return FlightMap(distances=distances, cells=cells, resolution=grid.resolution,
                     path_cells=np.concatenate(pieces or [np.zeros((0, 3), cell_type)]),
                     path_offsets=path_offsets)


def _paths_entering(fm: FlightMap, blocked: np.ndarray) -> np.ndarray:
    """(N, N) bool: the stored path between two nodes enters a cell of ``blocked``."""
    m = len(fm.cells)
    hit = np.zeros((m, m), bool)
    for i in range(m):
        for j in range(i + 1, m):
            start, length = fm.path_offsets[i, j]
            hit[i, j] = hit[j, i] = blocked[tuple(_cells_on(
                fm.path_cells[start:start + length].astype(int)).T)].any()
    return hit


def _cells_on(turns: np.ndarray) -> np.ndarray:
    """Every cell of a grid path from its turning cells (k, 3): between two of them, the
    same move repeated."""
    runs = [turns[:1]]
    for a, b in zip(turns[:-1], turns[1:]):
        count = int(np.abs(b - a).max())
        runs.append(a + np.sign(b - a) * np.arange(1, count + 1)[:, None])
    return np.concatenate(runs)
