"""The reference evaluator against hand-computed schedules and the paper's figures."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxga
from jaxga.errors import RouteError
from jaxga.evaluate import _no_wait_departure, evaluate, tolerance_excess, window_penalty
from jaxga.overrides import with_overrides
from jaxga.params import params_from_scenario
from jaxga.scenario_io import scenario_from_document

DIAG = 4 * np.sqrt(2) + 6  # octile distance from point 2's cell (5, 11) to the depot's (1, 1)


def test_wait_schedule_by_hand(tiny):
    """Route 0-1-2-0 under wait: take off to meet point 1's window, then fly on."""
    plan = evaluate(tiny, [[1, 2], [3]])
    route = plan.routes[0]
    assert route.depart == pytest.approx(10.0)
    v1, v2 = route.schedule
    assert (v1.arrival, v1.start, v1.end) == pytest.approx((20.0, 20.0, 25.0))
    assert (v2.arrival, v2.start, v2.end) == pytest.approx((29.0, 29.0, 34.0))
    assert route.return_ == pytest.approx(34.0 + DIAG)
    assert route.distance == pytest.approx(14.0 + DIAG)
    assert route.hover_s == pytest.approx(10.0)
    assert route.battery == pytest.approx((14.0 + DIAG) / 1000 + 10.0 / 1000)
    total = sum(r.distance for r in plan.routes)
    assert plan.costs == pytest.approx(
        {"fixed": 200.0, "flight": 0.01 * total, "hover": 0.001 * 20.0, "penalty": 0.0})
    assert plan.feasible and plan.uavs == 2


def test_wait_hovers_until_window_opens(tiny_document):
    """Route 0-2-1-0: leaves at once (point 2 is open), hovers at point 1 until it opens."""
    tiny_document["points"][0]["window"] = [25, 30]
    route = evaluate(scenario_from_document(tiny_document), [[2, 1], [3]]).routes[0]
    assert route.depart == 0.0
    v2, v1 = route.schedule
    assert v2.start == pytest.approx(DIAG)
    assert v1.arrival == pytest.approx(DIAG + 9.0) and v1.start == pytest.approx(25.0)
    assert v1.wait == pytest.approx(25.0 - DIAG - 9.0)
    assert route.hover_s == pytest.approx(10.0 + v1.wait)


def _tight(tiny_document):
    tiny_document["points"][1]["window"] = [25, 26]
    return scenario_from_document(tiny_document)


def test_late_penalty_under_wait(tiny_document):
    """Point 2 reached 3 s after its window closes costs 3 theta2."""
    plan = evaluate(_tight(tiny_document), [[1, 2], [3]])
    v2 = plan.routes[0].schedule[1]
    assert v2.late == pytest.approx(3.0) and v2.penalty == pytest.approx(30.0)
    assert plan.costs["penalty"] == pytest.approx(30.0) and plan.feasible


def test_no_wait_trades_an_early_start(tiny_document):
    """Under no_wait the take-off at t = 7 starts point 1 3 s early (1.5) to be on time at 2."""
    plan = evaluate(_tight(tiny_document), [[1, 2], [3]], policy="no_wait")
    route = plan.routes[0]
    assert route.depart == pytest.approx(7.0)
    v1, v2 = route.schedule
    assert v1.start == pytest.approx(17.0) and v1.early == pytest.approx(3.0)
    assert v1.penalty == pytest.approx(1.5) and v2.penalty == 0.0
    assert all(v.wait == 0.0 for v in route.schedule) and route.hover_s == pytest.approx(10.0)


def test_violations_listed_by_kind(tiny):
    """Battery, fleet, lateness beyond tolerance, unvisited and repeated points are reported."""
    params = with_overrides(params_from_scenario(tiny),
                            {"cruise_limit": 20.0, "fleet": 1, "speed": 0.1})
    plan = evaluate(tiny, [[1, 2], [2]], params=params)
    kinds = sorted(v.kind for v in plan.violations)
    assert kinds == ["battery", "battery", "fleet", "late", "late", "late", "repeated", "unvisited"]
    late = [v for v in plan.violations if v.kind == "late" and v.point == 1][0]
    assert late.route == 0 and late.amount == pytest.approx(100.0 - 40.0)
    assert not plan.feasible
    assert {v.point for v in plan.violations if v.kind == "unvisited"} == {3}


def test_no_wait_early_violation_on_hard_point(tiny_document):
    """A hard window that cannot be met without waiting is an early violation under no_wait."""
    tiny_document["points"][0]["tolerance"] = [20, 30]
    tiny_document["points"][1]["window"] = [12, 13]
    tiny_document["points"][1]["tolerance"] = [12, 13]
    tiny_document["fleet"]["size"] = 3
    s = scenario_from_document(tiny_document)
    plan = evaluate(s, [[1, 2], [3]], policy="no_wait")
    assert any(v.kind in ("early", "late") for v in plan.violations)
    assert not plan.feasible
    assert evaluate(s, [[2], [1], [3]], policy="no_wait").feasible


def test_paper_routes_on_open_map(open20):
    """The paper's hybrid routes fly 750.1 m; route 2 reaches point 8 about 2 s late (~33 yuan)."""
    routes = [[0, 2, 16, 6, 3, 4, 13, 0], [0, 14, 5, 11, 19, 7, 18, 8, 10, 17, 0],
              [0, 15, 12, 9, 20, 1, 0]]
    plan = evaluate(open20, routes)
    assert plan.distance == pytest.approx(750.1, abs=0.05)
    assert plan.uavs == 3 and plan.feasible
    late = [(r, v) for r, route in enumerate(plan.routes) for v in route.schedule if v.late > 0]
    assert len(late) == 1
    r, v = late[0]
    assert r == 1 and v.point == 8
    assert v.start - 481 == pytest.approx(2.0, abs=0.1)
    assert v.penalty == pytest.approx(16.7 * (v.start - 481)) and v.penalty == pytest.approx(33, abs=1)
    assert plan.cost == pytest.approx(300 + 0.002 * plan.distance + 0.001 * 820 + v.penalty)
    doc = plan.to_dict()
    assert doc["routes"][1]["points"] == routes[1]
    assert doc["routes"][0]["path"][0] == [5.5, 5.5, 0.5]


def test_unknown_point_is_a_route_error(tiny):
    """A route naming an id the scenario lacks is refused with the id."""
    with pytest.raises(RouteError, match="point 7"):
        evaluate(tiny, [[1, 7]])
    with pytest.raises(RouteError, match="depot in its middle"):
        evaluate(tiny, [[1, 0, 2]])


def test_parse_routes():
    """The CLI's route syntax drops the depot ends and refuses junk."""
    assert jaxga.plan.parse_routes("0-2-16-0;;0-14-5-0") == [[2, 16], [14, 5]]
    with pytest.raises(RouteError, match="route 2"):
        jaxga.plan.parse_routes("0-1-0;0-a-0")


windows = st.lists(
    st.tuples(st.floats(0, 200), st.floats(0, 60), st.floats(0, 40), st.floats(0, 40),
              st.floats(1, 50)),
    min_size=1, max_size=6)


@settings(max_examples=200, deadline=None)
@given(windows, st.floats(0.01, 2.0), st.floats(0.5, 40.0))
def test_no_wait_departure_is_optimal(points, theta1, theta2):
    """The chosen take-off is lexicographically optimal against a dense scan of take-offs."""
    s = np.array([p[0] for p in points])
    e = s + np.array([p[1] for p in points])
    S = s - np.array([p[2] for p in points])
    E = e + np.array([p[3] for p in points])
    offsets = np.cumsum([p[4] for p in points])
    t = _no_wait_departure(offsets, s, e, S, E, theta1, theta2)
    assert t >= 0

    def score(x):
        b = np.asarray(x)[..., None] + offsets
        return (tolerance_excess(b, S, E).sum(axis=-1),
                window_penalty(b, s, e, theta1, theta2).sum(axis=-1))

    best_excess, best_penalty = score(t)
    excess, penalty = score(np.linspace(0, 400, 4001))
    assert (excess >= best_excess - 1e-7).all()
    tied = excess <= best_excess + 1e-9
    assert (penalty[tied] >= best_penalty - 1e-7).all()
