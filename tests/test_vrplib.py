"""VRPLIB instances as scenarios (jaxga.read_vrplib, docs/solomon.md): the conventions, the
same scenario as the Solomon reader for a Solomon instance, errors, and a solve from the
command line repeated from its record."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
import vrplib

import jaxga
from jaxga.errors import ScenarioError
from jaxga.vrplib_io import read_vrplib
from tests.test_cli import run

C101 = Path(__file__).parent / "data" / "solomon" / "C101.txt"
XY = np.array([[0, 0], [3, 4], [6, 8], [1, 1], [7, 2.5]])


def _write(path: Path, **sections) -> Path:
    """A VRPLIB file of the toy CVRP (node 1 the depot), with ``sections`` added or replaced."""
    data = {"NAME": "toy", "TYPE": "CVRP", "DIMENSION": len(XY), "CAPACITY": 10,
            "EDGE_WEIGHT_TYPE": "EUC_2D", "NODE_COORD_SECTION": XY,
            "DEMAND_SECTION": np.array([0, 4, 5, 3, 6]), "DEPOT_SECTION": np.array([1, -1])}
    data.update(sections)
    specs = {k: v for k, v in data.items() if isinstance(v, (str, int, float))}
    vrplib.write_instance(path, {**specs, **{k: v for k, v in data.items() if k not in specs}})
    return path


def test_a_cvrp_file_reads_in_the_fields_conventions(tmp_path):
    """The toy CVRP: customers 1..4 in file order, loads and capacity, a vehicle per
    customer, exact Euclidean distances (or rounded to whole numbers), windows that never
    bind, and a hierarchical fixed cost above the distance of every plan."""
    s = read_vrplib(_write(tmp_path / "toy.vrp"))
    assert (s.name, s.n, s.fleet.size, s.fleet.capacity, s.policy) == ("toy", 4, 4, 10.0, "wait")
    assert s.ids.tolist() == [1, 2, 3, 4] and s.load.tolist() == [4, 5, 3, 6]
    np.testing.assert_array_equal(s.distances,
                                  np.hypot(*(XY[:, None] - XY[None]).transpose(2, 0, 1)))
    rounded = read_vrplib(tmp_path / "toy.vrp", distances="round")
    np.testing.assert_array_equal(rounded.distances, np.floor(s.distances + 0.5))
    assert rounded.distances[1, 4] == 4.0  # 4.03...
    for scenario in (s, rounded):
        worst = 0.0
        for order in itertools.permutations(range(1, 5)):  # one route, or every point alone
            for routes in ([list(order)], [[k] for k in order]):
                plan = jaxga.evaluate(scenario, routes, with_paths=False)
                # the single route carries 18 > 10: its capacity alone may break
                assert {v.kind for v in plan.violations} <= {"capacity"}
                worst = max(worst, plan.distance)
        assert scenario.costs.fixed > worst
    assert read_vrplib(tmp_path / "toy.vrp", objective="distance").costs.fixed == 0.0
    assert read_vrplib(tmp_path / "toy.vrp", vehicles=2).fleet.size == 2


def test_a_matrix_without_the_triangle_inequality_keeps_windows_and_fixed_cost(tmp_path):
    """Explicit distances of 1 to the depot and 100 between customers: the route through
    all three customers breaks no window nor battery, and the fixed cost exceeds its
    distance."""
    path = tmp_path / "far.vrp"
    vrplib.write_instance(path, {
        "NAME": "far", "TYPE": "CVRP", "DIMENSION": 4, "CAPACITY": 9,
        "EDGE_WEIGHT_TYPE": "EXPLICIT", "EDGE_WEIGHT_FORMAT": "FULL_MATRIX",
        "EDGE_WEIGHT_SECTION": np.array([[0, 1, 1, 1], [1, 0, 100, 100], [1, 100, 0, 100],
                                         [1, 100, 100, 0]]),
        "DEMAND_SECTION": np.array([0, 1, 1, 1]), "DEPOT_SECTION": np.array([1, -1])})
    s = read_vrplib(path)
    plan = jaxga.evaluate(s, [[1, 2, 3]], with_paths=False)
    assert plan.feasible and plan.distance == 202.0 and s.costs.fixed > 202.0


def test_a_depot_elsewhere_becomes_node_zero(tmp_path):
    """A depot given as node 3 comes first; the customers keep their file order."""
    s = read_vrplib(_write(tmp_path / "d3.vrp", DEPOT_SECTION=np.array([3, -1]),
                           DEMAND_SECTION=np.array([4, 5, 0, 3, 6])))
    order = [2, 0, 1, 3, 4]
    np.testing.assert_array_equal(s.distances, np.hypot(
        *(XY[order][:, None] - XY[order][None]).transpose(2, 0, 1)))
    assert s.load.tolist() == [4, 5, 3, 6]


def test_a_solomon_instance_in_vrplib_reads_as_the_solomon_reader(tmp_path):
    """C101 written in VRPLIB (as the DIMACS challenge's VRPTW files are) gives the Solomon
    reader's distances, windows, services, loads, ids and fleet, so a plan's distance and
    feasibility agree."""
    rows = np.loadtxt(C101, skiprows=9)
    path = tmp_path / "C101.vrp"
    vrplib.write_instance(path, {
        "NAME": "C101", "TYPE": "VRPTW", "DIMENSION": len(rows), "VEHICLES": 25,
        "CAPACITY": 200, "EDGE_WEIGHT_TYPE": "EUC_2D", "NODE_COORD_SECTION": rows[:, 1:3],
        "DEMAND_SECTION": rows[:, 3].astype(int), "TIME_WINDOW_SECTION": rows[:, 4:6].astype(int),
        "SERVICE_TIME_SECTION": rows[:, 6].astype(int), "DEPOT_SECTION": np.array([1, -1])})
    ours, theirs = read_vrplib(path), jaxga.read_solomon(C101)
    for field in ("distances", "windows", "tolerances", "service", "load", "ids"):
        np.testing.assert_array_equal(getattr(ours, field), getattr(theirs, field))
    assert ours.fleet == theirs.fleet
    routes = [list(range(k, min(k + 10, 101))) for k in range(1, 101, 10)]
    a = jaxga.evaluate(ours, routes, with_paths=False)
    b = jaxga.evaluate(theirs, routes, with_paths=False)
    assert (a.distance, a.feasible, len(a.violations)) == (b.distance, b.feasible,
                                                           len(b.violations))


def test_bad_files_and_options_are_refused_naming_them(tmp_path):
    toy = _write(tmp_path / "toy.vrp")
    cases = [
        (tmp_path / "missing.vrp", {}, "cannot be read"),
        (_write(tmp_path / "two.vrp", DEPOT_SECTION=np.array([1, 2, -1])), {},
         "one depot is supported"),
        (toy, {"distances": "truncated"}, "distances: must be one of 'exact', 'round'"),
        (toy, {"objective": "time"}, "objective: must be one of"),
        (toy, {"vehicles": 0}, "vehicles: must be a whole number >= 1"),
        (_write(tmp_path / "geo.vrp", EDGE_WEIGHT_TYPE="GEO"), {}, "EDGE_WEIGHT_TYPE 'GEO'"),
        (_write(tmp_path / "neg.vrp", DEMAND_SECTION=np.array([0, -4, 5, 3, 6])), {},
         "DEMAND: expected 5 finite values >= 0"),
        (_write(tmp_path / "cap.vrp", CAPACITY="lots"), {}, "CAPACITY: expected a number"),
        (_write(tmp_path / "fleet.vrp", VEHICLES="two"), {}, "vehicles: must be a whole number"),
        (_write(tmp_path / "xy.vrp", NODE_COORD_SECTION=XY[:, :1]), {},
         "NODE_COORD_SECTION: expected 5 rows of coordinates"),
        (_write(tmp_path / "zero.vrp", CAPACITY=0), {}, "zero.vrp: .*capacity"),
    ]
    no_capacity = tmp_path / "nocap.vrp"
    no_capacity.write_text(toy.read_text().replace("CAPACITY: 10\n", ""))
    with pytest.raises(ScenarioError, match="CAPACITY: missing, and the customers have demands"):
        read_vrplib(no_capacity)
    (tmp_path / "garbage.vrp").write_text("not an instance\n")
    with pytest.raises(ScenarioError, match="not a VRPLIB instance"):
        read_vrplib(tmp_path / "garbage.vrp")
    for path, options, message in cases:
        with pytest.raises(ScenarioError, match=message):
            read_vrplib(path, **options)
    explicit = tmp_path / "explicit.vrp"
    vrplib.write_instance(explicit, {
        "NAME": "m", "TYPE": "CVRP", "DIMENSION": 3, "CAPACITY": 5,
        "EDGE_WEIGHT_TYPE": "EXPLICIT", "EDGE_WEIGHT_FORMAT": "FULL_MATRIX",
        "EDGE_WEIGHT_SECTION": np.array([[0, 2, 3], [2, 0, 4], [3, 4, 0]]),
        "DEMAND_SECTION": np.array([0, 1, 1]), "DEPOT_SECTION": np.array([1, -1])})
    assert read_vrplib(explicit).distances.tolist() == [[0, 2, 3], [2, 0, 4], [3, 4, 0]]
    with pytest.raises(ScenarioError, match="'round' is for EUC_2D"):
        read_vrplib(explicit, distances="round")


def test_solve_format_vrplib_and_its_repeat_from_the_record(capsys, tmp_path):
    """`solve --format vrplib` plans the toy within the capacity, records the reader's
    options, and `solve --from` repeats it; the Solomon-only option is refused."""
    toy = str(_write(tmp_path / "toy.vrp"))
    code, out, err = run(capsys, "solve", toy, "--format", "vrplib", "--distances", "round",
                         "--variant", "hybrid", "--population", "16", "--generations", "3",
                         "--no-descend", "--json", "--quiet")
    assert code == 0, err
    document = json.loads(out)
    plan = document["best"]
    assert plan["feasible"] and max(route["load"] for route in plan["routes"]) <= 10
    assert document["request"]["scenario"]["reader"] == {
        "format": "vrplib", "distances": "round", "objective": "hierarchical", "vehicles": None}
    (tmp_path / "run.json").write_text(out)
    code, again, _ = run(capsys, "solve", "--from", str(tmp_path / "run.json"), "--json",
                         "--quiet")
    assert code == 0 and json.loads(again)["best"]["routes"] == plan["routes"]
    code, _, err = run(capsys, "info", toy, "--format", "vrplib", "--customers", "2")
    assert code == 2 and "--customers: only for --format solomon" in err
