"""Altitude limits, smoothed (any-angle) paths and the cost of sharp turns on the grid."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import jaxga
from jaxga.distances import cache_key, compute_flight_map
from jaxga.errors import ScenarioError
from jaxga.grid import Box, Grid, altitude_blocked, occupancy
from jaxga.report import scenario_summary
from jaxga.scenario_io import scenario_from_document
from jaxga.smoothing import line_of_sight
from jaxga.turns import sharp_turns, turn_angles


def _free_path(fm, blocked, i, j) -> None:
    """Every segment of path i -> j keeps to free cells (sampled finely)."""
    waypoints = fm.path(i, j) / fm.resolution
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        t = np.linspace(0.0, 1.0, 200)[:, None]
        cells = np.floor(a + t * (b - a)).astype(int)
        assert not blocked[tuple(cells.T)].any()


def _nodes(grid, rng, count):
    free = np.argwhere(~occupancy(grid) & (np.arange(grid.shape[2]) < 2)[None, None, :])
    return free[rng.choice(len(free), size=count, replace=False)] + 0.5


def test_line_of_sight_blocks_corner_cutting():
    blocked = np.zeros((4, 4, 1), dtype=bool)
    blocked[1, 0, 0] = True
    assert not line_of_sight(blocked, np.array([0, 0, 0]), np.array([1, 1, 0]))  # a corner
    assert line_of_sight(blocked, np.array([0, 1, 0]), np.array([3, 1, 0]))
    assert not line_of_sight(blocked, np.array([0, 0, 0]), np.array([3, 1, 0]))
    assert line_of_sight(blocked, np.array([0, 1, 0]), np.array([3, 3, 0]))


@pytest.mark.parametrize("seed", range(3))
def test_smooth_paths_are_never_longer_and_never_cut_a_blocked_cell(seed):
    """On a grid with walls, every smoothed distance is at most the grid one, at least the
    straight line between the cells, symmetric, and its path crosses no blocked cell; some
    paths get shorter."""
    rng = np.random.default_rng(seed)
    walls = (Box((10.0, 0.0, 0.0), (12.0, 25.0, 6.0)), Box((22.0, 10.0, 0.0), (24.0, 40.0, 6.0)))
    grid = Grid((36, 40, 6), 1.0, walls)
    nodes = _nodes(grid, rng, 10)
    plain = compute_flight_map(grid, nodes)
    smooth = compute_flight_map(dataclasses.replace(grid, paths="smooth"), nodes)
    straight = np.linalg.norm(np.floor(nodes)[:, None] - np.floor(nodes)[None], axis=-1)
    assert (smooth.distances <= plain.distances + 1e-9).all()
    assert (smooth.distances >= straight - 1e-9).all()
    np.testing.assert_array_equal(smooth.distances, smooth.distances.T)
    assert (smooth.distances < plain.distances - 1e-6).sum() > 10
    blocked = occupancy(grid)
    for i in range(len(nodes)):
        for j in range(i + 1, len(nodes)):
            _free_path(smooth, blocked, i, j)
            length = np.linalg.norm(np.diff(smooth.path(i, j), axis=0), axis=1).sum()
            assert length == pytest.approx(smooth.distances[i, j])


def test_max_altitude_is_honoured_by_every_path():
    """With a wall lower than the grid, flying over it is shorter; under a max altitude below
    the wall's top, no waypoint of any path lies above the limit and the paths go round."""
    wall = (Box((10.0, 0.0, 0.0), (12.0, 30.0, 4.0)),)
    nodes = np.array([[2.5, 5.5, 0.5], [20.5, 5.5, 0.5], [5.5, 20.5, 1.5], [25.5, 15.5, 0.5]])
    free = compute_flight_map(Grid((30, 40, 10), 1.0, wall), nodes)
    low = Grid((30, 40, 10), 1.0, wall, max_altitude=3.0)
    capped = compute_flight_map(low, nodes)
    assert (capped.distances >= free.distances - 1e-9).all()
    assert capped.distances[0, 1] > free.distances[0, 1]
    blocked = occupancy(low) | altitude_blocked(low, np.floor(nodes).astype(int))
    for i in range(4):
        for j in range(i + 1, 4):
            assert (capped.path(i, j)[:, 2] <= 3.0).all()
            _free_path(capped, blocked, i, j)


def test_min_altitude_leaves_a_column_above_each_node():
    grid = Grid((6, 6, 8), 1.0, min_altitude=3.0)
    blocked = altitude_blocked(grid, np.array([[1, 1, 0]]))
    assert blocked[2, 2, :3].all() and not blocked[2, 2, 3:].any()
    assert not blocked[1, 1, :].any()
    fm = compute_flight_map(grid, np.array([[1.5, 1.5, 0.5], [4.5, 4.5, 0.5]]))
    path = fm.path(0, 1)
    away = np.linalg.norm(path[:, :2] - path[:1, :2], axis=1) > 0
    home = np.linalg.norm(path[:, :2] - path[-1:, :2], axis=1) > 0
    assert (path[away & home, 2] >= 3.0).all()


def test_scenario_keys_are_validated_and_kept(tiny_document):
    tiny_document["grid"].update(max_altitude=4.0, min_altitude=1.0, paths="smooth")
    scenario = scenario_from_document(tiny_document)
    assert (scenario.grid.max_altitude, scenario.grid.min_altitude, scenario.grid.paths) == (
        4.0, 1.0, "smooth")
    assert "smooth paths; altitude 1-4 m" in scenario_summary(scenario)
    again = scenario_from_document(scenario.to_document())
    assert again.grid == scenario.grid
    for change, field in [({"paths": "curvy"}, "grid.paths"),
                          ({"min_altitude": 4.5}, "grid.min_altitude"),
                          ({"max_altitude": -1.0}, "grid.max_altitude")]:
        bad = {**tiny_document, "grid": {**tiny_document["grid"], **change}}
        with pytest.raises(ScenarioError, match=field):
            scenario_from_document(bad)
    high = {**tiny_document, "grid": {**tiny_document["grid"], "max_altitude": 0.2}}
    with pytest.raises(ScenarioError, match="max_altitude"):
        scenario_from_document(high)


def test_sharp_turns_cost_their_metres_on_each_leg():
    """An L-shaped corridor (one cell wide) forces the smooth path from one end to the other
    round its corner: one 90 degree turn, which costs ``turn_metres`` when ``max_turn`` is
    below 90 and nothing at 90 or above; a straight leg costs nothing either way."""
    inside = Box((1.0, 0.0, 0.0), (11.0, 10.0, 1.0))  # free: the column x = 0, the row y = 10
    grid = Grid((11, 11, 1), 1.0, (inside,), paths="smooth")
    nodes = np.array([[0.5, 0.5, 0.5], [10.5, 10.5, 0.5], [0.5, 10.5, 0.5]])
    plain = compute_flight_map(grid, nodes)
    np.testing.assert_allclose(turn_angles(plain.path(0, 1)), [90.0])
    assert plain.distances[0, 1] == pytest.approx(20.0)
    sharp_grid = dataclasses.replace(grid, max_turn=60.0, turn_metres=7.5)
    sharp = compute_flight_map(sharp_grid, nodes)
    blunt = compute_flight_map(dataclasses.replace(grid, max_turn=90.0, turn_metres=7.5), nodes)
    assert sharp.distances[0, 1] == sharp.distances[1, 0] == pytest.approx(27.5)
    np.testing.assert_array_equal(blunt.distances, plain.distances)
    for fm in (sharp, blunt):  # the legs along one arm of the corridor are straight
        assert fm.distances[0, 2] == fm.distances[1, 2] == pytest.approx(10.0)
        np.testing.assert_array_equal(fm.path(0, 1), plain.path(0, 1))
    keys = {cache_key(g, nodes) for g in (grid, sharp_grid,
                                          dataclasses.replace(sharp_grid, turn_metres=1.0))}
    assert len(keys) == 3
    with pytest.raises(ScenarioError, match="max_turn and turn_metres go together"):
        dataclasses.replace(grid, max_turn=60.0)


def test_a_turn_counts_only_when_sharper_than_max_turn():
    """A grid path on an open grid turns by exactly 45 degrees (from a diagonal to an axis
    step): at ``max_turn`` 45 it costs nothing, at 44.9 each such turn costs its metres."""
    grid = Grid((12, 8, 1), 1.0)
    nodes = np.array([[0.5, 0.5, 0.5], [9.5, 3.5, 0.5]])
    plain = compute_flight_map(grid, nodes)
    angles = turn_angles(plain.path(0, 1))
    assert len(angles) >= 1 and np.allclose(angles, 45.0)
    for max_turn, counted in [(45.0, 0), (44.9, len(angles))]:
        fm = compute_flight_map(dataclasses.replace(grid, max_turn=max_turn, turn_metres=4.0),
                                nodes)
        assert fm.distances[0, 1] == pytest.approx(plain.distances[0, 1] + 4.0 * counted)


def test_turn_keys_are_validated_and_kept(tiny_document):
    """The turn keys round-trip through the document and show in the summary; a bad value, a
    key without the other or a type that is not a number is an error naming the field."""
    tiny_document["grid"].update(max_turn=45.0, turn_metres=3.0)
    scenario = scenario_from_document(tiny_document)
    assert (scenario.grid.max_turn, scenario.grid.turn_metres) == (45.0, 3.0)
    assert scenario_from_document(scenario.to_document()).grid == scenario.grid
    assert "turns over 45 deg cost 3 m" in scenario_summary(scenario)
    for change, field in [({"max_turn": -1.0}, "grid.max_turn"),
                          ({"max_turn": 180.0}, "grid.max_turn: must be below 180"),
                          ({"max_turn": True}, "grid.max_turn: expected a number"),
                          ({"turn_metres": "2"}, "grid.turn_metres: expected a number"),
                          ({"turn_metres": -1.0}, "grid.turn_metres"),
                          ({"turn_metres": None}, "grid.max_turn: needs grid.turn_metres"),
                          ({"max_turn": None}, "grid.turn_metres: needs grid.max_turn")]:
        grid = {k: v for k, v in {**tiny_document["grid"], **change}.items() if v is not None}
        with pytest.raises(ScenarioError, match=field):
            scenario_from_document({**tiny_document, "grid": grid})


def test_smooth_paths_shorten_factory20():
    """On factory20, smoothed paths shorten the total over every pair and the distance of a
    plan, and with turns over 30 degrees at 2 m each they turn sharply far less often than
    grid paths (docs/model.md quotes these amounts)."""
    scenario = jaxga.load_scenario("factory20")
    smooth = dataclasses.replace(scenario, grid=dataclasses.replace(scenario.grid,
                                                                    paths="smooth"))
    plain = jaxga.flight_map(scenario)
    shortened = jaxga.flight_map(smooth, use_cache=False)
    assert (shortened.distances <= plain.distances + 1e-9).all()
    assert shortened.distances.sum() < plain.distances.sum()
    routes = [[2, 16, 18, 8, 17], [14, 5, 11, 19, 7, 10, 20, 1], [15, 12, 6, 9, 3, 4, 13]]

    def flown(s, fm):
        return jaxga.evaluate(s, routes, flight_map=fm).distance

    assert flown(scenario, plain) == pytest.approx(719.85, abs=0.005)
    assert flown(smooth, shortened) == pytest.approx(685.82, abs=0.005)
    for s, fm, count, metres in [(scenario, plain, 854, 875.85), (smooth, shortened, 71, 693.82)]:
        turns = sharp_turns(fm.path_cells, fm.path_offsets, 30.0)
        assert turns.sum() // 2 == count
        turned = dataclasses.replace(fm, distances=fm.distances + 2.0 * turns)
        assert flown(s, turned) == pytest.approx(metres, abs=0.005)
