"""Scenarios without a grid: a given distance matrix (scenario_from_matrices, or ``distances``
in the document) and ``[grid] metric = "euclidean"``."""

from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest

import jaxga
from jaxga.errors import ScenarioError
from jaxga.plots import route_map
from jaxga.report import scenario_summary
from jaxga.scenario_io import load_scenario, scenario_from_document
from jaxga.toml_text import to_toml

PAPER_ROUTES = [[2, 16, 6, 3, 4, 13], [14, 5, 11, 19, 7, 18, 8, 10, 17], [15, 12, 9, 20, 1]]


def _from_open20(open20, **changes):
    """factory20-open as a matrix scenario: its own distance matrix, windows, fleet and costs."""
    arguments = dict(distances=jaxga.flight_map(open20).distances, windows=open20.windows,
                     service=open20.service, tolerances=open20.tolerances, ids=open20.ids,
                     fleet=open20.fleet, costs=open20.costs, policy=open20.policy)
    return jaxga.scenario_from_matrices(**{**arguments, **changes})


@pytest.fixture(scope="module")
def matrix20():
    """factory20-open's matrix, windows and costs, without its grid or positions."""
    return _from_open20(jaxga.load_scenario("factory20-open"))


def test_paper_routes_cost_the_same(open20, matrix20):
    """The paper's routes cost on the matrix scenario what they cost on factory20-open."""
    plan = jaxga.evaluate(matrix20, PAPER_ROUTES)
    reference = jaxga.evaluate(open20, PAPER_ROUTES)
    assert (round(plan.distance, 1), plan.uavs, plan.feasible) == (750.1, 3, True)
    assert plan.cost == reference.cost and plan.costs == reference.costs


def test_flight_map_is_the_matrix(matrix20, tmp_path, monkeypatch):
    """flight_map returns the given matrix as float64, with no search and no cache file."""
    monkeypatch.setenv("JAXGA_CACHE_DIR", str(tmp_path))
    fm = jaxga.flight_map(matrix20)
    assert fm.distances.dtype == np.float64
    np.testing.assert_array_equal(fm.distances, matrix20.distances)
    assert fm.cells is None and fm.path(0, 3).shape == (0, 3)
    assert not list(tmp_path.iterdir())


def test_straight_legs_between_positions(open20):
    """With positions, every path is the straight leg between its two nodes' positions."""
    nodes = open20.node_positions
    s = _from_open20(open20, positions=nodes[:, :2])
    fm = jaxga.flight_map(s)
    np.testing.assert_array_equal(fm.path(0, 5), nodes[[0, 5], :2])
    assert fm.route_path([0, 2, 16, 0]).shape == (4, 2)


def test_fingerprint_covers_the_matrix(open20, matrix20):
    """Changing one distance changes the fingerprint; a TOML round trip keeps it."""
    distances = matrix20.distances.copy()
    distances[3, 4] += 1.0
    assert _from_open20(open20, distances=distances).fingerprint() != matrix20.fingerprint()
    text = to_toml(matrix20.to_document())
    again = scenario_from_document(tomllib.loads(text))
    assert again.fingerprint() == matrix20.fingerprint()
    np.testing.assert_array_equal(again.distances, matrix20.distances)


BAD_MATRICES = [
    # (argument changes, words the message must hold)
    ({"distances": np.zeros((20, 20))}, ["distances", "expected shape (21, 21)", "(20, 20)"]),
    ({"distances": np.zeros((21, 20))}, ["distances", "(21, 20)"]),
    ({"windows": np.zeros((20, 3))}, ["windows", "expected shape (n, 2)", "(20, 3)"]),
    ({"service": np.zeros(19)}, ["service", "expected shape (20,)"]),
    ({"positions": np.zeros((20, 2))}, ["positions", "expected shape (21, n)"]),
    ({"fleet": {"size": 2, "speed": 0.0, "cruise_limit": 1.0, "hover_limit": 1.0}},
     ["fleet.speed", "positive", "0.0"]),
    ({"policy": "late"}, ["timing.policy", "'late'"]),
    ({"ids": np.r_[1, 1, np.arange(3, 21)]}, ["points[1].id", "duplicate id 1"]),
    ({"positions": np.zeros((21, 4))}, ["depot.position", "2 or 3 numbers"]),
]


@pytest.mark.parametrize("changes,words", BAD_MATRICES, ids=[w[0] for _, w in BAD_MATRICES])
def test_bad_arguments_named(open20, changes, words):
    """A bad argument gives one ScenarioError line naming the argument and the value."""
    with pytest.raises(ScenarioError) as info:
        _from_open20(open20, **changes)
    message = str(info.value)
    assert "\n" not in message and message.startswith("scenario_from_matrices: ")
    for word in words:
        assert word in message, message


@pytest.mark.parametrize("entry,value,words", [
    ((2, 5), -1.0, ["distances[2][5]", "at least 0", "-1.0"]),
    ((3, 3), 2.0, ["distances[3][3]", "must be 0", "2.0"]),
    ((0, 7), np.inf, ["distances[0][7]", "finite", "inf"]),
    ((4, 1), np.nan, ["distances[4][1]", "finite", "nan"]),
])
def test_bad_distance_entries_named(open20, matrix20, entry, value, words):
    """A negative, non-finite or non-zero diagonal distance is named by its entry."""
    distances = matrix20.distances.copy()
    distances[entry] = value
    with pytest.raises(ScenarioError) as info:
        _from_open20(open20, distances=distances)
    for word in words:
        assert word in str(info.value), str(info.value)


def test_window_entries_named(open20):
    """A window out of order is named as the document names it, by point and id."""
    windows = open20.windows.copy()
    windows[2] = [50.0, 40.0]
    with pytest.raises(ScenarioError, match=r"points\[2\] \(id 3\)\.window: start 50 is after"):
        _from_open20(open20, windows=windows)


def _matrix_document():
    """A three-point document with a distances matrix and no positions."""
    return {
        "name": "three",
        "distances": [[0, 10, 20, 30], [10, 0, 15, 25], [20, 15, 0, 12], [30, 25, 12, 0]],
        "fleet": {"size": 2, "speed": 1.0, "cruise_limit": 1000.0, "hover_limit": 1000.0},
        "costs": {"fixed": 100.0, "flight_per_m": 0.01, "hover_per_s": 0.001,
                  "early_per_s": 0.5, "late_per_s": 10.0},
        "points": [{"id": k, "window": [0, 500], "service": 5.0} for k in (1, 2, 3)],
    }


def test_document_with_distances(tmp_path):
    """A TOML file with a distances matrix loads, evaluates and prints without positions."""
    path = tmp_path / "three.toml"
    path.write_text(to_toml(_matrix_document()), encoding="utf-8")
    s = load_scenario(path)
    assert s.metric == "matrix" and s.grid is None and s.node_positions is None
    assert jaxga.evaluate(s, [[1, 2, 3]]).distance == 10 + 15 + 12 + 30
    assert "a given distance matrix" in scenario_summary(s)


@pytest.mark.parametrize("change,words", [
    (lambda d: d.update(grid={"shape": [5, 5, 5], "resolution": 1.0}), ["distances", "[grid]"]),
    (lambda d: d.pop("distances"), ["grid: missing required key"]),
    (lambda d: d["distances"].pop(), ["distances", "4 rows of 4 numbers"]),
    (lambda d: d["distances"][1].__setitem__(2, "far"), ["distances[1][2]", "'far'"]),
    (lambda d: d["points"][0].update(position=[1, 2]), ["points[0].position", "no position"]),
    (lambda d: d.update(depot={"position": [0, 0]}), ["points[0].position", "missing"]),
])
def test_document_errors_named(change, words):
    """A matrix document that is inconsistent names the field."""
    document = _matrix_document()
    change(document)
    with pytest.raises(ScenarioError) as info:
        scenario_from_document(document, source="m.toml")
    for word in words:
        assert word in str(info.value), str(info.value)


def test_euclidean_metric(tiny_document):
    """[grid] metric = "euclidean" measures straight lines between the positions, in float64,
    and admits no obstacles."""
    document = copy.deepcopy(tiny_document)
    document["grid"] = {"metric": "euclidean"}
    s = scenario_from_document(document)
    nodes = s.node_positions
    expected = np.linalg.norm(nodes[:, None] - nodes[None], axis=-1)
    np.testing.assert_allclose(jaxga.flight_map(s).distances, expected, rtol=1e-15)
    assert s.metric == "euclidean" and s.to_document()["grid"] == {"metric": "euclidean"}
    document["grid"]["obstacles"] = []
    with pytest.raises(ScenarioError, match=r"grid\.obstacles: unknown key"):
        scenario_from_document(document)


def test_diagnose_works_without_a_grid(matrix20):
    """check_scenario finds nothing on the matrix copy of factory20-open, and names a point
    a slow fleet cannot reach in time."""
    assert jaxga.check_scenario(matrix20) == []
    findings = jaxga.check_scenario(matrix20, {"speed": 0.01})
    assert findings and str(findings[0]).startswith("point 1: its tolerance window closes")


def test_route_map_of_straight_legs(open20, tmp_path):
    """The route map of a matrix scenario with positions is a PNG of points and straight legs;
    without positions it says there is nothing to draw."""
    s = _from_open20(open20, positions=open20.node_positions[:, :2])
    png = route_map(jaxga.evaluate(s, PAPER_ROUTES), s, tmp_path / "map.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    no_positions = _from_open20(open20)
    with pytest.raises(ScenarioError, match="no positions, so there is nothing to draw"):
        route_map(jaxga.evaluate(no_positions, PAPER_ROUTES), no_positions, tmp_path / "x.png")


def test_solve_runs_on_a_matrix(matrix20):
    """solve() runs on a matrix scenario and returns plans of its points."""
    result = jaxga.solve(matrix20, seeds=2, variant="hybrid", population=30, generations=5)
    best = min(result.plans, key=lambda p: p.cost)
    assert sorted(i for r in best.routes for i in r.points if i) == list(range(1, 21))
