"""3D A*: exactness against closed forms and an independent Dijkstra, paths, symmetry, cache."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from jaxga import astar
from jaxga.astar import compute_flight_map, flight_map, octile
from jaxga.grid import Box, Grid, occupancy


def _random_free_positions(rng, blocked, count):
    free = np.argwhere(~blocked)
    return free[rng.choice(len(free), size=count, replace=False)] + 0.5


def test_open_grid_equals_octile(rng):
    """On an empty grid every A* distance equals the closed-form 3D octile distance."""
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


@pytest.mark.parametrize("connectivity", [26, 6])
def test_equals_independent_dijkstra(rng, connectivity):
    """On random small obstacle maps A* equals scipy's Dijkstra on the same graph."""
    for trial in range(6):
        shape = (9, 8, 4)
        boxes = []
        for _ in range(5):
            lo = rng.integers(0, shape)
            hi = np.minimum(lo + rng.integers(1, 4, size=3), shape)
            boxes.append(Box(tuple(map(float, lo)), tuple(map(float, hi))))
        grid = Grid(shape, 1.0, tuple(boxes), connectivity)
        blocked = occupancy(grid)
        graph = _reference_graph(blocked, connectivity)
        pos = _random_free_positions(rng, blocked, 6)
        flat = np.ravel_multi_index(np.floor(pos).astype(int).T, shape)
        ref = dijkstra(graph, indices=flat)[:, flat]
        if not np.isfinite(ref).all():
            with pytest.raises(Exception, match="cannot be reached"):
                compute_flight_map(grid, pos)
            continue
        fm = compute_flight_map(grid, pos)
        np.testing.assert_allclose(fm.distances, ref, atol=1e-9, err_msg=f"trial {trial}")


def test_paths_fly_around_obstacles(rng):
    """Every step of every path is a legal move: free cells, no corner cut, lengths add up."""
    grid = Grid((20, 20, 6), 1.0, (Box((5.0, 0.0, 0.0), (7.0, 15.0, 4.0)),
                                   Box((10.0, 5.0, 0.0), (12.0, 20.0, 6.0))))
    blocked = occupancy(grid)
    pos = _random_free_positions(rng, blocked, 8)
    fm = compute_flight_map(grid, pos)
    for i, j in itertools.permutations(range(8), 2):
        turns = np.floor(fm.path(i, j)).astype(int)
        assert tuple(turns[0]) == tuple(np.floor(pos[i]).astype(int))
        assert tuple(turns[-1]) == tuple(np.floor(pos[j]).astype(int))
        length = 0.0
        for a, b in zip(turns[:-1], turns[1:]):
            delta = b - a
            steps = np.abs(delta).max()
            unit = delta // steps
            assert np.array_equal(unit * steps, delta), "turning cells are joined by straight runs"
            for k in range(steps):
                c0, c1 = a + k * unit, a + (k + 1) * unit
                span = tuple(slice(min(x, y), max(x, y) + 1) for x, y in zip(c0, c1))
                assert not blocked[span].any(), f"path {i}->{j} crosses or cuts {c0}->{c1}"
            length += steps * np.sqrt(np.abs(unit).sum())
        assert length == pytest.approx(fm.distances[i, j])


def test_symmetric_with_zero_diagonal(factory20):
    """The factory20 matrix is symmetric, zero on the diagonal, and at least the octile bound."""
    fm = flight_map(factory20)
    np.testing.assert_array_equal(fm.distances, fm.distances.T)
    assert (np.diag(fm.distances) == 0).all()
    cells = fm.cells
    bound = octile(cells[:, None] - cells[None])
    assert (fm.distances >= bound - 1e-9).all() and (fm.distances > bound + 1e-6).any()


def test_cache_second_call_reads_file(open20, tmp_path, monkeypatch):
    """The second call loads the cached file and does not search again; results are equal."""
    monkeypatch.setenv("JAXGA_CACHE_DIR", str(tmp_path))
    first = flight_map(open20)
    assert len(list(tmp_path.glob("flightmap-*.npz"))) == 1

    def fail(*args, **kwargs):
        raise AssertionError("searched again")

    monkeypatch.setattr(astar, "compute_flight_map", fail)
    second = flight_map(open20)
    np.testing.assert_array_equal(first.distances, second.distances)
    np.testing.assert_array_equal(first.path(3, 7), second.path(3, 7))


def test_cache_key_tracks_what_changes_the_result():
    """Obstacles, resolution and connectivity change the key; a move within a cell does not."""
    pos = np.array([[1.2, 1.0, 0.0], [5.0, 5.0, 1.0]])
    base = Grid((10, 10, 5), 1.0)
    key = astar.cache_key(base, pos)
    assert astar.cache_key(base, pos + 0.3) == key
    assert astar.cache_key(base, pos + 1.0) != key
    assert astar.cache_key(Grid((10, 10, 5), 0.5), pos) != key
    assert astar.cache_key(Grid((10, 10, 5), 1.0, connectivity=6), pos) != key
    assert astar.cache_key(Grid((10, 10, 5), 1.0, (Box((3.0, 3.0, 0.0), (4.0, 4.0, 1.0)),)), pos) != key


def test_corrupt_cache_is_recomputed(open20, tmp_path, monkeypatch):
    """A damaged cache file is ignored and rewritten."""
    monkeypatch.setenv("JAXGA_CACHE_DIR", str(tmp_path))
    good = flight_map(open20)
    (path,) = tmp_path.glob("flightmap-*.npz")
    path.write_bytes(b"not a zip file")
    again = flight_map(open20)
    np.testing.assert_array_equal(good.distances, again.distances)
    with np.load(path, allow_pickle=False) as data:
        np.testing.assert_array_equal(data["distances"], good.distances)
