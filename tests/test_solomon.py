"""Solomon VRPTW instances as scenarios (docs/solomon.md): reading, conventions, the
hierarchical objective, and a solve from the command line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import jaxga
from jaxga.errors import ScenarioError
from jaxga.solomon import read_solomon
from tests.test_cli import run

C101 = Path(__file__).parent / "data" / "solomon" / "C101.txt"


def test_c101_reads_as_the_literature_states():
    """C101: depot (40, 50) due 1236, 25 vehicles of capacity 200, 100 customers; hard
    windows; Euclidean distances in double precision; speed 1, so travel time = distance."""
    s = read_solomon(C101)
    assert (s.name, s.n, s.fleet.size, s.fleet.capacity, s.policy) == ("C101", 100, 25, 200.0,
                                                                        "wait")
    np.testing.assert_array_equal(s.depot, [40.0, 50.0])
    np.testing.assert_array_equal(s.windows, s.tolerances)
    assert s.windows[0].tolist() == [912.0, 967.0] and s.service[0] == 90 and s.load[0] == 10
    assert s.distances[0, 1] == pytest.approx(np.hypot(5, 18), abs=0)
    assert s.fleet.speed == 1.0 and s.fleet.cruise_limit == s.fleet.hover_limit == 2 * 1236
    assert s.ids.tolist() == list(range(1, 101))


def test_cuts_conventions_and_objectives():
    """The 25-customer cut keeps the first 25; truncated distances drop below one decimal;
    the hierarchical fixed cost exceeds any plan's distance, the distance objective has none."""
    cut = read_solomon(C101, customers=25, distances="truncated", objective="distance")
    assert (cut.name, cut.n, cut.costs.fixed) == ("C101.25", 25, 0.0)
    np.testing.assert_array_equal(cut.distances, np.floor(cut.distances * 10 + 1e-9) / 10)
    assert cut.distances[0, 1] == 18.6  # sqrt(349) = 18.68...
    exact = read_solomon(C101, customers=25)
    round_trips = exact.distances[0, 1:].sum() + exact.distances[1:, 0].sum()
    assert exact.costs.fixed > round_trips
    # one route per customer is the longest plan the triangle inequality allows
    one_each = jaxga.evaluate(exact, [[i] for i in range(1, 26)])
    assert one_each.distance < exact.costs.fixed and one_each.feasible


def test_bad_files_and_arguments_are_named(tmp_path):
    """A missing file, a short customer row or a cut beyond the file: one line naming it."""
    with pytest.raises(ScenarioError, match="no-such.txt: cannot be read"):
        read_solomon(tmp_path / "no-such.txt")
    text = C101.read_text().splitlines()
    text[12] = "    3      42         66         10         65        146"
    (tmp_path / "short.txt").write_text("\n".join(text))
    with pytest.raises(ScenarioError, match=r"short.txt: line 13: expected 7 numbers .* got 6"):
        read_solomon(tmp_path / "short.txt")
    text = C101.read_text().splitlines()
    text[14] = text[14].replace("42", "x2", 1)
    (tmp_path / "typo.txt").write_text("\n".join(text))
    with pytest.raises(ScenarioError, match=r"typo.txt: line 15: expected 7 numbers"):
        read_solomon(tmp_path / "typo.txt")
    text = C101.read_text().splitlines()
    text[10] = "    1      45         68         10        912       1200         90   "
    (tmp_path / "late.txt").write_text("\n".join(text))
    with pytest.raises(ScenarioError, match=r"late.txt: customer 1: its due date 1200 .* "
                                            r"passes the depot's due date 1236"):
        read_solomon(tmp_path / "late.txt")
    with pytest.raises(ScenarioError, match=r"customers: must be a whole number from 1 to 100 "
                                            r"\(got 101\)"):
        read_solomon(C101, customers=101)
    with pytest.raises(ScenarioError, match="objective: must be one of"):
        read_solomon(C101, objective="vehicles")


def test_solve_from_the_command_line(capsys, tmp_path):
    """``jaxga solve --format solomon`` on C101's 25-customer cut (distance objective,
    truncated distances) plans feasibly with no route over the capacity (460 units of load,
    200 a vehicle: at least 3 vehicles); the record keeps the reader and repeats from its
    file; an unknown reader and the Solomon options without --format are refused. (The
    memetic search reaches the cut's optimum, 3 / 191.3: BENCHMARKS.md, "Solomon VRPTW"; the
    paper's GA keeps this test's compilation short.)"""
    code, out, _ = run(capsys, "solve", str(C101), "--format", "solomon", "--customers", "25",
                       "--distances", "truncated", "--objective", "distance", "--seeds", "1",
                       "--variant", "hybrid", "--population", "60", "--generations", "5",
                       "--no-descend", "--json", "--quiet")
    assert code == 0
    document = json.loads(out)
    plan = document["best"]
    assert plan["feasible"] and plan["uavs"] >= 3
    assert max(route["load"] for route in plan["routes"]) <= 200
    assert sum(route["load"] for route in plan["routes"]) == 460
    assert document["request"]["scenario"]["reader"] == {
        "format": "solomon", "customers": 25, "distances": "truncated", "objective": "distance"}
    (tmp_path / "run.json").write_text(out)
    code, again, _ = run(capsys, "solve", "--from", str(tmp_path / "run.json"), "--json",
                         "--quiet")
    assert code == 0 and json.loads(again)["best"]["routes"] == plan["routes"]
    document["request"]["scenario"]["reader"]["format"] = "nonesuch"
    (tmp_path / "other.json").write_text(json.dumps(document))
    code, _, err = run(capsys, "solve", "--from", str(tmp_path / "other.json"), "--quiet")
    assert code == 2 and "scenario reader 'nonesuch' is unknown" in err
    code, _, err = run(capsys, "info", str(C101), "--customers", "25")
    assert code == 2 and "--customers: only for --format solomon" in err
