"""The distances of a map that gained obstacles, from the map before (jaxga/remap.py)."""

import dataclasses

import numpy as np
import pytest

import jaxga
from jaxga.distances import compute_flight_map
from jaxga.grid import Box, occupancy
from jaxga.remap import _cells_on, updated_flight_map

ZONE = Box((40.0, 55.0, 0.0), (52.0, 70.0, 50.0), "no_fly")


def test_a_map_with_a_new_zone_equals_its_full_computation(factory20):
    """factory20 with a no-fly zone, some points gone and a new node: the same distances as a
    full computation, and every kept or new path runs from its node's cell to the other's
    through free cells only."""
    grid = dataclasses.replace(factory20.grid, obstacles=factory20.grid.obstacles + (ZONE,))
    blocked = occupancy(grid)
    nodes = factory20.node_positions
    free = [p for p in nodes[:16] if not blocked[tuple(np.floor(p).astype(int))]]
    positions = np.vstack(free + [[70.85, 29.5, 1.5]])  # a UAV on a leg: a new node
    labels = ["depot"] + [f"node {k}" for k in range(1, len(positions))]
    updated = updated_flight_map(jaxga.flight_map(factory20), grid, positions, labels)
    full = compute_flight_map(grid, positions, labels)
    np.testing.assert_allclose(updated.distances, full.distances, rtol=1e-12)
    np.testing.assert_array_equal(updated.cells, full.cells)
    for i in range(len(positions)):
        for j in range(i + 1, len(positions)):
            start, length = updated.path_offsets[i, j]
            cells = _cells_on(updated.path_cells[start:start + length].astype(int))
            assert not blocked[tuple(cells.T)].any(), (i, j)
            np.testing.assert_array_equal(cells[[0, -1]], updated.cells[[i, j]])


@pytest.mark.parametrize("change", [{"paths": "smooth"}, {"max_altitude": 30.0},
                                    {"max_turn": 30.0, "turn_metres": 2.0}])
def test_maps_whose_paths_depend_on_more_than_their_cells_are_computed_afresh(factory20,
                                                                              change):
    grid = dataclasses.replace(factory20.grid, obstacles=factory20.grid.obstacles + (ZONE,),
                               **change)
    assert updated_flight_map(jaxga.flight_map(factory20), grid, factory20.node_positions[:3],
                              ["depot", "a", "b"]) is None
