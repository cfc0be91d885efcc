"""Infeasibility diagnostics: impossible points named with their reason, the fleet lower bound
valid for every feasible plan, and the CLI reporting both before a run."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import jaxga
from jaxga.cli import main
from jaxga.diagnose import (
    _workload_bound, check_scenario, diagnose, fleet_lower_bound, route_points_bound,
)
from jaxga.evaluate import evaluate_indices
from jaxga.scenario_io import scenario_from_document

from tests.conftest import random_problem


def _tiny(document):
    return scenario_from_document(document, source="tiny")


def test_a_point_whose_tolerance_closes_before_any_arrival_is_named(tiny_document):
    """Point 3 lies 14+ m from the depot at 1 m/s; a window closing at 5 s cannot be met."""
    tiny_document["points"][2].update(window=[2, 4], tolerance=[1, 5])
    findings = check_scenario(_tiny(tiny_document))
    assert [f.point for f in findings] == [3]
    assert "tolerance window closes at 5 s, before the earliest arrival" in str(findings[0])
    assert str(findings[0]).startswith("point 3:")


def test_a_point_beyond_the_battery_is_named(tiny_document):
    """A 10 s flight battery cannot carry a UAV to point 3 and back."""
    tiny_document["fleet"]["cruise_limit"] = 10.0
    findings = check_scenario(_tiny(tiny_document))
    points = [f for f in findings if f.point is not None]
    assert {f.point for f in points} == {1, 2, 3}
    assert all("of a battery" in f.reason for f in points)


def test_a_fleet_too_small_is_reported(tiny_document):
    """Three points with the same one-second window far apart need three UAVs."""
    for point in tiny_document["points"]:
        point.update(window=[50, 51], tolerance=[50, 51], service=5.0)
    scenario = _tiny(tiny_document)
    fm = jaxga.flight_map(scenario)
    assert fleet_lower_bound(jaxga.params_from_scenario(scenario), fm.distances) == 3
    findings = check_scenario(scenario, flight_map=fm)
    assert findings[-1].point is None and "any plan needs at least 3" in str(findings[-1])


def test_no_finding_on_the_shipped_scenarios():
    """The shipped scenarios can be served, by 1 UAV at the least by these bounds."""
    for name in ("factory20", "factory20-open"):
        assert check_scenario(jaxga.load_scenario(name)) == []


def _fewest_uavs(distances, params, ids, n: int = 5) -> int | None:
    """Fewest routes of an oracle-feasible plan (flexible policy) over every partition of
    every tour of the n points, by brute force (None: no feasible plan)."""
    fewest = None
    for tour in itertools.permutations(range(1, n + 1)):
        for cuts in itertools.product([False, True], repeat=n - 1):
            routes, current = [], [tour[0]]
            for point, cut in zip(tour[1:], cuts):
                if cut:
                    routes.append(current)
                    current = []
                current.append(point)
            routes.append(current)
            if len(routes) >= (fewest or n + 1):
                continue
            if evaluate_indices(distances, params, routes, policy="flexible", ids=ids).feasible:
                fewest = len(routes)
    return fewest


def test_the_fleet_bound_holds_for_every_feasible_plan():
    """On random small instances, no oracle-feasible partition of any tour uses fewer UAVs
    than the bound, and a point found impossible goes with no feasible plan at all; the
    instances include both kinds (some with a feasible plan, some with an impossible point)."""
    feasible = impossible = 0
    for seed, battery in itertools.product(range(4), (400.0, 150.0)):
        rng = np.random.default_rng(seed)
        distances, params, ids = random_problem(rng, 5, slack=0.3, battery=battery, fleet=5)
        fewest = _fewest_uavs(distances, params, ids)
        found = any(f.point is not None for f in diagnose(params, distances, ids[1:]))
        assert fewest is None or fleet_lower_bound(params, distances) <= fewest, seed
        assert not (found and fewest is not None), seed
        feasible += fewest is not None
        impossible += found
    assert feasible >= 4 and impossible >= 2, (feasible, impossible)


def test_a_point_reached_sooner_through_another_is_not_named():
    """Where the direct leg to a point is longer than a flight through another point (the
    metres of sharp turns, a given matrix), the checks read the shorter flight: point 2 lies
    100 m from the depot but 20 m away through point 1, so the route 0-1-2-0 serves it
    before its window closes at 30 s, and neither it nor the fleet of one is reported."""
    _, params, ids = random_problem(np.random.default_rng(0), 2, fleet=1)
    distances = np.array([[0.0, 10.0, 100.0], [10.0, 0.0, 10.0], [100.0, 10.0, 0.0]])
    f = lambda x: np.asarray(x, dtype=np.float64)  # noqa: E731
    params = params.replace(speed=f(1.0), service=f([0.0, 0.0]), window_start=f([0.0, 0.0]),
                            tolerance_start=f([0.0, 0.0]), window_end=f([50.0, 30.0]),
                            tolerance_end=f([50.0, 30.0]), cruise_limit=f(1000.0),
                            hover_limit=f(1000.0))
    assert evaluate_indices(distances, params, [[1, 2]], policy="wait", ids=ids).feasible
    assert diagnose(params, distances, ids[1:]) == []
    assert fleet_lower_bound(params, distances) == 1


def test_the_workload_bound_holds_and_binds():
    """Windows crowded into a short span: the workload bound (what the inspections due in a
    span need) is never above the fewest UAVs of a feasible plan, it binds (above 1) here,
    and the fleet lower bound includes it."""
    bounds, fewest, fleet = [], [], []
    for seed in range(8):
        rng = np.random.default_rng(100 + seed)
        distances, params, ids = random_problem(rng, 5, slack=0.2, battery=4000.0, fleet=5)
        start = rng.uniform(0, 60, 5)
        params = params.replace(window_start=start, window_end=start + 60,
                                tolerance_start=np.maximum(start - 10, 0),
                                tolerance_end=start + 80)
        bounds.append(_workload_bound(params, distances))
        fewest.append(_fewest_uavs(distances, params, ids))
        fleet.append(fleet_lower_bound(params, distances))
    for bound, least in zip(bounds, fewest):
        assert least is None or bound <= least
    assert min(bounds) > 1
    assert all(f >= b for f, b in zip(fleet, bounds))


def test_cli_reports_findings_then_an_infeasible_run(capsys):
    """At 0.05 m/s most points cannot be reached in time: info stays quiet about overrides,
    solve warns by point before the run, says in its first line that no plan is feasible,
    with the violations, and exits non-zero."""
    code = main(["solve", "factory20-open", "--set", "speed=0.05", "--variant", "hybrid",
                 "--population", "20",
                 "--generations", "2", "--no-descend", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 3
    assert err.splitlines()[0].startswith("warning: point 1: its tolerance window closes at 888 s")
    first = out.splitlines()[0]
    assert first.startswith("no feasible plan found: the best plan has ")
    assert "after its tolerance window" in first


def test_cli_info_lists_the_checks(capsys):
    """info ends with the fleet bound and the findings (none on the shipped map)."""
    assert main(["info", "factory20-open"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[-1] == ("feasibility checks: any plan needs at least 2 UAV(s) "
                                    "(5 available); no point is impossible to serve")


@pytest.mark.parametrize("seed", range(4))
def test_no_feasible_route_holds_more_points_than_the_bound(seed):
    """Random single routes on instances with small batteries: every one that breaks no
    constraint of its own (windows open all day, so the battery decides) has at most the
    bound's points."""
    rng = np.random.default_rng(seed)
    distances, params, ids = random_problem(rng, 12, battery=300.0, fleet=12)
    open_all_day = np.full(12, 1e6)
    params = params.replace(window_start=np.zeros(12), tolerance_start=np.zeros(12),
                            window_end=open_all_day, tolerance_end=open_all_day)
    bound = route_points_bound(params, distances)
    assert 1 <= bound < 12
    longest = 0
    for _ in range(300):
        size = int(rng.integers(1, 13))
        route = list(rng.permutation(12)[:size] + 1)
        plan = evaluate_indices(distances, params, [route], policy="flexible", ids=ids)
        if all(v.kind == "unvisited" for v in plan.violations):  # the route itself is fine
            longest = max(longest, size)
    assert 0 < longest <= bound


@pytest.mark.parametrize("seed", range(4))
def test_no_route_within_its_windows_holds_more_points_than_the_bound(seed):
    """Random single routes, visited in the order of their windows, on instances whose
    windows fit in a short day and whose batteries are large (so the windows decide): every
    one that breaks no constraint of its own has at most the bound's points."""
    rng = np.random.default_rng(seed)
    distances, params, ids = random_problem(rng, 12, battery=1e6, fleet=12)
    params = params.replace(**{name: np.asarray(getattr(params, name)) * 0.4 for name in (
        "window_start", "window_end", "tolerance_start", "tolerance_end")})
    bound = route_points_bound(params, distances)
    assert 1 <= bound < 12
    longest = 0
    for _ in range(600):
        chosen = rng.permutation(12)[:int(rng.integers(1, 13))]
        route = list(chosen[np.argsort(np.asarray(params.window_start)[chosen])] + 1)
        plan = evaluate_indices(distances, params, [route], policy="flexible", ids=ids)
        if all(v.kind == "unvisited" for v in plan.violations):
            longest = max(longest, len(route))
    assert 0 < longest <= bound


def test_the_window_bound_is_tight_where_the_inspections_just_fit():
    """Four points 1 s apart (and from the depot), 10 s inspections, every tolerance window
    [5, 27]: three inspections fit (starts 5, 16, 27), a fourth never does, and the bound
    says 3."""
    rng = np.random.default_rng(0)
    _, params, ids = random_problem(rng, 4, battery=1e6, fleet=4, capacity_share=1.0)
    distances = np.ones((5, 5)) - np.eye(5)
    window = np.full(4, 5.0), np.full(4, 27.0)
    params = params.replace(speed=np.float64(1.0), service=np.full(4, 10.0),
                            window_start=window[0], tolerance_start=window[0],
                            window_end=window[1], tolerance_end=window[1])
    assert route_points_bound(params, distances) == 3
    three = evaluate_indices(distances, params, [[1, 2, 3]], policy="wait", ids=ids)
    assert [v.kind for v in three.violations] == ["unvisited"]
    for order in itertools.permutations(range(1, 5)):
        plan = evaluate_indices(distances, params, [list(order)], policy="flexible", ids=ids)
        assert any(v.kind in ("early", "late") for v in plan.violations)
