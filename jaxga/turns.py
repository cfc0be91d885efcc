"""Sharp turns: the cost a scenario puts on the turns of its flight paths (docs/model.md,
``grid.max_turn``). A turn is a waypoint inside a leg's path; its angle is the change of
direction there, 0 degrees straight on and 180 back. Each turn sharper than ``max_turn``
costs ``turn_metres`` metres of flight (the time to slow down, turn and speed up again, as
the distance flown in that time), added to the leg's distance, so that time, battery and
cost all see it. The legs meet at the depot and the points, where a UAV is at rest (it takes
off, lands or hovers to inspect), so no turn is counted there."""

from __future__ import annotations

import numpy as np

# Degrees by which a turn must exceed max_turn to count: the angles come from float64 unit
# vectors, and a grid path's 45 and 90 degree turns must not flip with a rounding.
ANGLE_TOL = 1e-9


def turn_angles(waypoints: np.ndarray) -> np.ndarray:
    """The turn at each inner waypoint of a polyline ``waypoints`` (k, d) of distinct
    consecutive points, degrees, shape (max(k - 2, 0),)."""
    legs = np.diff(np.asarray(waypoints, dtype=float), axis=0)
    legs = legs / np.linalg.norm(legs, axis=1, keepdims=True)
    cosine = (legs[:-1] * legs[1:]).sum(axis=1)
    return np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))


def sharp_turns(path_cells: np.ndarray, path_offsets: np.ndarray, max_turn: float
                ) -> np.ndarray:
    """(m, m) int: the turns sharper than ``max_turn`` degrees of each path ``i -> j`` of a
    flight map's turning cells (``path_cells``, ``path_offsets`` as in
    :class:`jaxga.distances.FlightMap`), symmetric (a path flown backwards turns by the same
    angles), zero diagonal."""
    m = path_offsets.shape[0]
    counts = np.zeros((m, m), dtype=np.int64)
    for i in range(m):
        for j in range(i + 1, m):
            start, length = path_offsets[i, j]
            angles = turn_angles(path_cells[start:start + length])
            counts[i, j] = counts[j, i] = int((angles > max_turn + ANGLE_TOL).sum())
    return counts
