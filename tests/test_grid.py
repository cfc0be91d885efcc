"""Occupancy grid rasterisation and reachability."""

from __future__ import annotations

import numpy as np

from jaxga.grid import Box, Cylinder, Grid, cell_of, occupancy, reachable


def test_box_blocks_every_overlapped_cell():
    """A box blocks floor(min/r) .. ceil(max/r) - 1 on each axis."""
    grid = Grid((10, 10, 10), 2.0, (Box((2.5, 0.0, 3.9), (6.0, 2.1, 4.0)),))
    blocked = occupancy(grid)
    expected = np.zeros((10, 10, 10), dtype=bool)
    expected[1:3, 0:2, 1:2] = True
    np.testing.assert_array_equal(blocked, expected)


def test_box_clipped_to_grid():
    """A box reaching beyond the grid blocks only the cells inside it."""
    blocked = occupancy(Grid((4, 4, 4), 1.0, (Box((-5.0, 2.0, 0.0), (1.0, 9.0, 9.0)),)))
    assert blocked.sum() == 1 * 2 * 4 and blocked[0, 2:, :].all()


def test_cylinder_blocks_cells_meeting_the_disk():
    """A cylinder blocks the cells whose square meets the open disk, at its heights only."""
    blocked = occupancy(Grid((10, 10, 4), 1.0, (Cylinder((5.0, 5.0), 1.4, (1.0, 3.0)),)))
    assert not blocked[:, :, 0].any() and not blocked[:, :, 3].any()
    layer = blocked[:, :, 1]
    assert layer[4:6, 4:6].all() and layer[4, 3] and layer[3, 5] and layer[6, 4]
    assert not layer[3, 3] and not layer[6, 6]  # nearest corner sqrt 2 > 1.4 away
    np.testing.assert_array_equal(layer, blocked[:, :, 2])
    assert layer.sum() == 12


def test_cell_of():
    """Positions map to floor(p / r); outside the grid is None."""
    grid = Grid((10, 5, 2), 0.5)
    assert cell_of(grid, [4.99, 0.0, 0.6]) == (9, 0, 1)
    assert cell_of(grid, [5.0, 0.0, 0.0]) is None
    assert cell_of(grid, [-0.01, 0.0, 0.0]) is None


def test_reachable_through_gap_only():
    """A wall with a one-cell gap keeps both sides connected; closing the gap splits them."""
    blocked = np.zeros((5, 5, 1), dtype=bool)
    blocked[2, :4, 0] = True
    assert reachable(blocked, (0, 0, 0))[4, 0, 0]
    blocked[2, 4, 0] = True
    assert not reachable(blocked, (0, 0, 0))[4, 0, 0]
