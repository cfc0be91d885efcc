"""Smooth paths: grid shortest paths shortened by line-of-sight shortcuts (docs/model.md,
``grid.paths = "smooth"``). Cells are integer (x, y, z) indices of the occupancy grid; a
segment joins two cells' centres."""

from __future__ import annotations

import itertools

import numpy as np


def line_of_sight(blocked: np.ndarray, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether the straight segment between the centres of cells ``a`` and ``b`` ((3,) int)
    meets only free cells of ``blocked``: every cell it passes through, and where it crosses
    an edge or a corner of cells, every cell around it (the grid's no-corner-cutting rule)."""
    p = np.asarray(a, dtype=float) + 0.5
    d = np.asarray(b, dtype=float) + 0.5 - p
    crossings = [np.array([0.0, 1.0])]
    for axis in range(3):
        if d[axis] != 0:
            lo, hi = sorted((p[axis], p[axis] + d[axis]))
            planes = np.arange(np.floor(lo) + 1, np.ceil(hi))
            crossings.append((planes - p[axis]) / d[axis])
    t = np.unique(np.concatenate(crossings))
    inside = p + ((t[:-1] + t[1:]) / 2)[:, None] * d
    boundary = p + t[:, None] * d
    eps = 1e-9
    corners = np.array(list(itertools.product((-eps, eps), repeat=3)))
    touched = np.floor(np.concatenate([inside, (boundary[:, None, :] + corners).reshape(-1, 3)]))
    touched = touched.astype(int)
    if (touched < 0).any() or (touched >= np.asarray(blocked.shape)).any():
        return False
    return not blocked[tuple(touched.T)].any()


def smoothed_path(blocked: np.ndarray, turns: np.ndarray) -> np.ndarray:
    """A path's turning cells (k, 3) shortened by line-of-sight shortcuts: from each kept
    cell, on to the farthest later one in sight (:func:`line_of_sight`). The result is a
    subsequence of ``turns`` and never longer, since each shortcut replaces a stretch of
    the path by a straight segment."""
    kept, at = [0], 0
    while at < len(turns) - 1:
        to = len(turns) - 1
        while to > at + 1 and not line_of_sight(blocked, turns[at], turns[to]):
            to -= 1
        kept.append(to)
        at = to
    return turns[kept]


def smoothed(blocked: np.ndarray, path_cells: np.ndarray, path_offsets: np.ndarray,
             resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distances (m, m) metres, path cells and offsets (as in
    :class:`jaxga.distances.FlightMap`) with every path ``i -> j`` (``i < j``) smoothed
    (:func:`smoothed_path`); a distance is then the polyline's length."""
    m = path_offsets.shape[0]
    distances = np.zeros((m, m))
    offsets = np.zeros_like(path_offsets)
    pieces, total = [], 0
    for i, j in itertools.combinations(range(m), 2):
        start, length = path_offsets[i, j]
        turns = smoothed_path(blocked, path_cells[start:start + length].astype(int))
        distances[i, j] = distances[j, i] = resolution * np.linalg.norm(
            np.diff(turns, axis=0), axis=1).sum()
        offsets[i, j] = (total, len(turns))
        pieces.append(turns.astype(path_cells.dtype))
        total += len(turns)
    return distances, np.concatenate(pieces or [path_cells[:0]]), offsets
