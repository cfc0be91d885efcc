"""Grid shortest paths: exactness against closed forms, an independent Dijkstra and the pairwise
A* they replaced; legal paths; symmetry; the cache."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from jaxga import distances
from jaxga.distances import SQRT2, SQRT3, compute_flight_map, flight_map, octile
from jaxga.grid import Box, Grid, occupancy


def _random_free_positions(rng, blocked, count):
    free = np.argwhere(~blocked)
    return free[rng.choice(len(free), size=count, replace=False)] + 0.5


def test_open_grid_equals_octile(rng):
    """On an empty grid every shortest-path distance equals the closed-form 3D octile distance."""
    grid = Grid((40, 30, 12), 1.0)
    pos = rng.integers(0, [40, 30, 12], size=(12, 3)) + rng.uniform(0, 0.99, size=(12, 3))
    fm = compute_flight_map(grid, pos)
    cells = np.floor(pos)
    expected = octile(cells[:, None, :] - cells[None, :, :])
    np.testing.assert_allclose(fm.distances, expected, rtol=0, atol=1e-9)


def test_resolution_scales_distances(rng):
    """Distances are steps times the resolution."""
    pos = rng.uniform(0, 20, size=(5, 3))
    fine = compute_flight_map(Grid((10, 10, 10), 2.0), pos)
    cells = np.floor(pos / 2.0)
    np.testing.assert_allclose(fine.distances, 2.0 * octile(cells[:, None] - cells[None]), atol=1e-9)


def test_octile_formula():
    """octile() sorts the offsets: sqrt3 c + sqrt2 (b - c) + (a - b)."""
    assert octile([3, -1, 2]) == pytest.approx(np.sqrt(3) + np.sqrt(2) + 1)
    assert octile([0, 0, -7]) == 7.0


def _reference_graph(blocked, connectivity):
    """The 26- (or 6-) neighbour graph without corner cutting, built independently."""
    shape = blocked.shape
    index = np.arange(blocked.size).reshape(shape)
    rows, cols, weights = [], [], []
    for cell in itertools.product(*map(range, shape)):
        if blocked[cell]:
            continue
        for move in itertools.product((-1, 0, 1), repeat=3):
            if not any(move) or (connectivity == 6 and sum(map(abs, move)) != 1):
                continue
            other = tuple(c + m for c, m in zip(cell, move))
            if any(o < 0 or o >= n for o, n in zip(other, shape)):
                continue
            span = [range(min(c, o), max(c, o) + 1) for c, o in zip(cell, other)]
            if any(blocked[b] for b in itertools.product(*span)):
                continue
            rows.append(index[cell])
            cols.append(index[other])
            weights.append(np.sqrt(sum(map(abs, move))))
    return csr_matrix((weights, (rows, cols)), shape=(blocked.size, blocked.size))


def _random_boxes(rng, shape, count):
    """``count`` random boxes of 1 to 3 cells a side inside a grid of ``shape`` cells."""
    boxes = []
    for _ in range(count):
        lo = rng.integers(0, shape)
        hi = np.minimum(lo + rng.integers(1, 4, size=3), shape)
        boxes.append(Box(tuple(map(float, lo)), tuple(map(float, hi))))
    return tuple(boxes)


def _assert_legal_paths(fm, blocked, connectivity=26):
    """Every path i -> j starts and ends at the nodes' cells, moves by straight runs of legal
    steps (free cells, no corner cut, axis steps only when 6-connected), and its step counts
    give exactly the distance (in cells times the resolution)."""
    m = len(fm.cells)
    for i, j in itertools.permutations(range(m), 2):
        turns = np.floor(fm.path(i, j) / fm.resolution).astype(int)
        assert tuple(turns[0]) == tuple(fm.cells[i]) and tuple(turns[-1]) == tuple(fm.cells[j])
        counts = np.zeros(4, dtype=int)
        for a, b in zip(turns[:-1], turns[1:]):
            delta = b - a
            steps = np.abs(delta).max()
            unit = delta // steps
            assert np.array_equal(unit * steps, delta), "turning cells are joined by straight runs"
            assert connectivity == 26 or np.abs(unit).sum() == 1, "a diagonal step on a 6-grid"
            for k in range(steps):
                c0, c1 = a + k * unit, a + (k + 1) * unit
                span = tuple(slice(min(x, y), max(x, y) + 1) for x, y in zip(c0, c1))
                assert not blocked[span].any(), f"path {i}->{j} crosses or cuts {c0}->{c1}"
            counts[np.abs(unit).sum()] += steps
        exact = (counts[1] + SQRT2 * counts[2] + SQRT3 * counts[3]) * fm.resolution
        assert fm.distances[i, j] == exact, f"path {i}->{j}: {counts} steps"


@pytest.mark.parametrize("connectivity", [26, 6])
def test_equals_independent_dijkstra(rng, connectivity):
    """On random small obstacle maps the distances equal scipy's Dijkstra on an independently
    built graph, and every path is legal and as long as its distance."""
    for trial in range(6):
        shape = (9, 8, 4)
        grid = Grid(shape, 1.0, _random_boxes(rng, shape, 5), connectivity)
        blocked = occupancy(grid)
        graph = _reference_graph(blocked, connectivity)
        pos = _random_free_positions(rng, blocked, 8)
        flat = np.ravel_multi_index(np.floor(pos).astype(int).T, shape)
        ref = dijkstra(graph, indices=flat)[:, flat]
        if not np.isfinite(ref).all():
            with pytest.raises(Exception, match="cannot be reached"):
                compute_flight_map(grid, pos)
            continue
        fm = compute_flight_map(grid, pos)
        np.testing.assert_allclose(fm.distances, ref, atol=1e-9, err_msg=f"trial {trial}")
        np.testing.assert_array_equal(fm.distances, fm.distances.T)
        _assert_legal_paths(fm, blocked, connectivity)


@pytest.mark.parametrize("connectivity", [26, 6])
def test_search_box_keeps_shortest_paths(rng, connectivity):
    """Cutting off sky and open ground around nodes near the floor changes no distance: they
    equal the independent Dijkstra on the whole grid."""
    shape = (14, 12, 9)
    grid = Grid(shape, 1.0, (Box((4.0, 0.0, 0.0), (6.0, 9.0, 3.0)),
                             Box((8.0, 3.0, 0.0), (10.0, 12.0, 2.0))), connectivity)
    blocked = occupancy(grid)
    low = blocked.copy()
    low[:3, :, :] = low[12:, :, :] = low[:, :, 2:] = True  # nodes in x 3..11, z 0..1
    pos = _random_free_positions(rng, low, 8)
    box = distances.search_box(blocked, np.floor(pos).astype(int))
    assert np.prod([b.stop - b.start for b in box]) < blocked.size
    flat = np.ravel_multi_index(np.floor(pos).astype(int).T, shape)
    ref = dijkstra(_reference_graph(blocked, connectivity), indices=flat)[:, flat]
    fm = compute_flight_map(grid, pos)
    np.testing.assert_allclose(fm.distances, ref, atol=1e-9)
    _assert_legal_paths(fm, blocked, connectivity)


def test_search_box_of_factory20(factory20):
    """factory20's searches skip the sky above the chimney (z >= 41) and the open strips past
    the outermost nodes and buildings."""
    blocked = occupancy(factory20.grid)
    cells = np.floor(factory20.node_positions).astype(int)
    assert distances.search_box(blocked, cells) == (slice(5, 91), slice(5, 96), slice(0, 41))


def test_paths_fly_around_obstacles(rng):
    """Every step of every path is a legal move: free cells, no corner cut, lengths add up."""
    grid = Grid((20, 20, 6), 1.0, (Box((5.0, 0.0, 0.0), (7.0, 15.0, 4.0)),
                                   Box((10.0, 5.0, 0.0), (12.0, 20.0, 6.0))))
    blocked = occupancy(grid)
    fm = compute_flight_map(grid, _random_free_positions(rng, blocked, 8))
    _assert_legal_paths(fm, blocked)


def test_nodes_sharing_a_cell():
    """Two positions in one cell are 0 m apart, and the path between them is that one cell."""
    pos = np.array([[1.2, 1.5, 0.5], [1.7, 1.1, 0.2], [6.5, 3.5, 2.5]])
    fm = compute_flight_map(Grid((8, 6, 4), 1.0), pos)
    assert fm.distances[0, 1] == 0.0 and fm.distances[0, 2] == fm.distances[1, 2] > 0
    np.testing.assert_array_equal(fm.path(0, 1), [[1.5, 1.5, 0.5]])


# Row 0 and the sum of factory20's matrix from the pairwise heapq A* (commit 6a9d6ee).
PAIRWISE_FACTORY20_ROW0 = [
    0.0, 106.99494936611666, 15.535169427003229, 67.20421698531537, 91.53104068079222,
    93.09958317571602, 63.99101354971894, 51.53104068079221, 40.38890505706126,
    78.95744755198507, 65.99101354971894, 66.53104068079222, 57.744244116388636,
    33.602108492657685, 12.388905057061256, 25.414213562373096, 26.53104068079221,
    26.65685424949238, 41.53104068079221, 59.777810114122516, 76.8863797401196,
]
PAIRWISE_FACTORY20_SUM = 19029.614590736008


def test_factory20_equals_pairwise_astar(factory20):
    """The factory20 matrix is the one the pairwise A* gave, to the last bit."""
    fm = flight_map(factory20)
    np.testing.assert_array_equal(fm.distances[0], PAIRWISE_FACTORY20_ROW0)
    assert float(fm.distances.sum()) == PAIRWISE_FACTORY20_SUM


def test_symmetric_with_zero_diagonal(factory20):
    """The factory20 matrix is symmetric, zero on the diagonal, and at least the octile bound."""
    fm = flight_map(factory20)
    np.testing.assert_array_equal(fm.distances, fm.distances.T)
    assert (np.diag(fm.distances) == 0).all()
    cells = fm.cells
    bound = octile(cells[:, None] - cells[None])
    assert (fm.distances >= bound - 1e-9).all() and (fm.distances > bound + 1e-6).any()


def test_cache_second_call_reads_file(tiny, tmp_path, monkeypatch):
    """The second call loads the cached file and does not search again; every field and every
    path comes back unchanged, with its dtype."""
    monkeypatch.setenv("JAXGA_CACHE_DIR", str(tmp_path))
    first = flight_map(tiny)
    assert len(list(tmp_path.glob("flightmap-*.npz"))) == 1

    def fail(*args, **kwargs):
        raise AssertionError("searched again")

    monkeypatch.setattr(distances, "compute_flight_map", fail)
    second = flight_map(tiny)
    for field in ("distances", "cells", "path_cells", "path_offsets"):
        a, b = getattr(first, field), getattr(second, field)
        assert a.dtype == b.dtype, field
        np.testing.assert_array_equal(a, b, err_msg=field)
    assert first.path_cells.dtype == np.int16
    assert second.resolution == first.resolution
    for i, j in itertools.permutations(range(len(first.cells)), 2):
        np.testing.assert_array_equal(first.path(i, j), second.path(i, j))


def test_cache_key_tracks_what_changes_the_result():
    """Obstacles, resolution and connectivity change the key; a move within a cell does not."""
    pos = np.array([[1.2, 1.0, 0.0], [5.0, 5.0, 1.0]])
    base = Grid((10, 10, 5), 1.0)
    key = distances.cache_key(base, pos)
    assert distances.cache_key(base, pos + 0.3) == key
    assert distances.cache_key(base, pos + 1.0) != key
    assert distances.cache_key(Grid((10, 10, 5), 0.5), pos) != key
    assert distances.cache_key(Grid((10, 10, 5), 1.0, connectivity=6), pos) != key
    assert distances.cache_key(Grid((10, 10, 5), 1.0, (Box((3.0, 3.0, 0.0), (4.0, 4.0, 1.0)),)), pos) != key


def test_corrupt_cache_is_recomputed(tiny, tmp_path, monkeypatch):
    """A damaged cache file is ignored and rewritten."""
    monkeypatch.setenv("JAXGA_CACHE_DIR", str(tmp_path))
    good = flight_map(tiny)
    (path,) = tmp_path.glob("flightmap-*.npz")
    path.write_bytes(b"not a zip file")
    again = flight_map(tiny)
    np.testing.assert_array_equal(good.distances, again.distances)
    with np.load(path, allow_pickle=False) as data:
        np.testing.assert_array_equal(data["distances"], good.distances)
