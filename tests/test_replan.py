"""Re-planning in flight: the state of the fleet at the events, the rest of the day, and the
``replan`` command (docs/replan.md)."""

import csv
import json

import numpy as np
import pytest

import jaxga
from jaxga.cli import main
from jaxga.errors import ScenarioError
from jaxga.grid import cell_of, occupancy
from jaxga.replan import replan
from jaxga.replan.events import events_from_document
from jaxga.scenario_io import scenario_from_document

SCENARIO = "factory20"
# A plan of factory20 (302.26 yuan): at 600 s UAV 1 inspects point 20 (until 611 s), UAV 2
# flies from 3 to 4, UAV 3 waits at 17 for its window.
ROUTES = [[2, 19, 11, 7, 9, 20, 10, 13], [14, 5, 12, 6, 3, 4, 1], [15, 16, 18, 8, 17]]
ZONE = {"kind": "no_fly", "min": [40.0, 55.0, 0.0], "max": [52.0, 70.0, 50.0]}
EVENTS = {"at": 600.0, "obstacles": [ZONE], "out_of_service": [2], "remove": [13],
          "points": [{"id": 21, "position": [60.0, 20.0, 1.0], "window": [650.0, 760.0],
                      "tolerance": [620.0, 800.0], "service": 40.0}],
          "changes": [{"id": 1, "window": [760.0, 900.0], "tolerance": [720.0, 940.0]}]}


@pytest.fixture(scope="module")
def morning():
    return jaxga.evaluate(jaxga.load_scenario(SCENARIO), ROUTES)


@pytest.fixture(scope="module")
def noon(morning):
    return replan(morning, EVENTS, scenario=SCENARIO, seeds=2, time_limit=2.0)


def test_with_no_events_the_plan_stands(morning):
    """Nothing but the time: no search, each UAV's rest of its route as it was, and where a
    UAV is at a point (inspecting, or waiting) its times and battery exactly the plan's."""
    done = replan(morning, {"at": 600.0}, scenario=SCENARIO)
    assert done.result is None and done.changes == ("kept",) * 3
    states = {u.label: u for u in done.fleet}
    assert [states[f"UAV {k}"].done for k in (1, 2, 3)] == [
        (2, 19, 11, 7, 9, 20), (14, 5, 12, 6, 3), (15, 16, 18, 8)]
    assert states["UAV 1"].ready == pytest.approx(611.0)  # its inspection of 20 finishes
    assert states["UAV 2"].between == (3, 4)
    for u in done.fleet:  # what it has flown: from its centre to where it is
        np.testing.assert_allclose(u.flown[0], [5.5, 5.5, 0.5])
        np.testing.assert_allclose(u.flown[-1], u.position, atol=0.5)  # (its cell's centre)
    by_label = {r.uav: r for r in done.plan.routes}
    assert [list(by_label[f"UAV {k}"].points[1:-1]) for k in (1, 2, 3)] == [[10, 13], [4, 1],
                                                                             [17]]
    for k in (1, 3):  # at a point: exactly the plan's schedule and battery
        before, after = morning.routes[k - 1], by_label[f"UAV {k}"]
        starts = [v.start for v in before.schedule][-len(after.schedule):]
        np.testing.assert_allclose([v.start for v in after.schedule], starts, rtol=1e-12)
        assert after.battery == pytest.approx(before.battery, rel=1e-9)
        assert after.return_ == pytest.approx(before.return_, rel=1e-12)
    # on a leg: where its path puts it (distances from the cell it is in: within a cell); it
    # hovers there, not at 4, until it may arrive as 4's window opens (on the same battery)
    before, after = morning.routes[1], by_label["UAV 2"]
    assert after.schedule[0].start == pytest.approx(before.schedule[-2].start, abs=1.5)
    assert after.battery == pytest.approx(before.battery, abs=1e-3)


@pytest.mark.parametrize("policy", ["no_wait", "flexible"])
def test_with_no_events_a_uav_at_a_point_keeps_its_times_under_every_policy(policy):
    """Under the other policies too, a UAV inspecting (or waiting at) a point when nothing
    happens keeps the plan's starts, landing and battery."""
    plan = jaxga.evaluate(jaxga.load_scenario(SCENARIO), ROUTES, policy=policy)
    inspecting = plan.routes[0].schedule[3]
    at = (inspecting.start + inspecting.end) / 2
    done = replan(plan, {"at": at}, scenario=SCENARIO)
    at_point = [u for u in done.fleet if u.status == "flying" and u.between is None]
    assert any(u.label == "UAV 1" for u in at_point)
    by_label = {r.uav: r for r in done.plan.routes}
    for u in at_point:
        before, after = plan.routes[u.route - 1], by_label[u.label]
        starts = [v.start for v in before.schedule][len(u.done):]
        np.testing.assert_allclose([v.start for v in after.schedule], starts, rtol=1e-12)
        assert after.battery == pytest.approx(before.battery, rel=1e-9)
        assert after.return_ == pytest.approx(before.return_, rel=1e-12)


def test_a_replan_of_a_replan_keeps_the_uavs_states(noon):
    """Re-planning the noon plan: a UAV out of service stays so, and a UAV not yet ready at
    the new time stays where and as it was."""
    flying = {u.label: u for u in noon.scenario.in_flight}
    assert flying["UAV 2"].out_of_service
    waiting = max(flying.values(), key=lambda u: u.ready)
    at = (noon.at + waiting.ready) / 2
    again = replan(noon.plan, {"at": at}, scenario=noon.scenario)
    states = {u.label: u for u in again.fleet}
    assert states["UAV 2"].out_of_service
    assert {u.label: u.out_of_service for u in again.scenario.in_flight}["UAV 2"]
    assert next(r for r in again.plan.routes if r.uav == "UAV 2").points == (0, 0)
    state = states[waiting.label]
    np.testing.assert_array_equal(state.position, waiting.position)
    assert (state.ready, state.battery_used) == (waiting.ready, waiting.battery_used)
    with pytest.raises(ScenarioError, match="at: the plan begins at 600 s"):
        replan(noon.plan, {"at": 500.0}, scenario=noon.scenario)


def test_point_ids_stay_unique_over_a_chain_of_replans(noon):
    """The rest of the day retires the ids of the points inspected or removed by then (and
    keeps them through its document), so a later re-plan's new point may not take one."""
    retired = set(noon.scenario.retired)
    assert 13 in retired and 2 in retired  # removed; inspected by UAV 1 before 600 s
    assert not retired & set(noon.scenario.ids.tolist())
    again = scenario_from_document(noon.scenario.to_document())
    assert again.retired == noon.scenario.retired
    point = {"id": 13, "position": [60.0, 20.0, 1.0], "window": [900.0, 960.0], "service": 5.0}
    with pytest.raises(ScenarioError, match=r"points\[0\].id: id 13 is taken by a point an earlier"):
        replan(noon.plan, {"at": 700.0, "points": [point]}, scenario=noon.scenario)
    document = noon.scenario.to_document()
    document["timing"]["retired"] = [int(noon.scenario.ids[0])]
    with pytest.raises(ScenarioError, match=r"timing.retired\[0\]: a point of the scenario"):
        scenario_from_document(document)
    document["timing"]["retired"] = [99, 99]
    with pytest.raises(ScenarioError, match=r"timing.retired\[1\]: duplicate id"):
        scenario_from_document(document)


def test_before_take_off_the_whole_plan_stands(morning):
    done = replan(morning, {"at": 0.0}, scenario=SCENARIO)
    assert all(u.status == "ground" for u in done.fleet)
    assert done.plan.cost == pytest.approx(morning.cost, rel=1e-12)
    assert [r.points for r in done.plan.routes] == [r.points for r in morning.routes]


def test_a_replan_keeps_what_is_done_avoids_new_zones_and_lands_every_uav(morning, noon):
    """A no-fly zone over UAV 1's point, UAV 2 lost, a point added, one removed, a window
    moved: the new plan serves exactly what is left, once; no path enters the zone; every
    UAV in the air lands within its battery; the evaluator agrees with its cost."""
    done_points = {p for u in noon.fleet for p in u.done}
    served = [p for r in noon.plan.routes for p in r.points if p]
    assert sorted(served) == sorted({1, 4, 10, 17, 21})
    assert not done_points & set(served) and 13 not in served
    lost = next(r for r in noon.plan.routes if r.uav == "UAV 2")
    assert lost.points == (0, 0) and lost.battery <= 1.0
    assert noon.plan.feasible
    assert any("UAV 1 is inside a new obstacle" in n for n in noon.notes)
    blocked = occupancy(noon.scenario.grid)
    for route in noon.plan.routes:
        for a, b in zip(route.path[:-1], route.path[1:]):
            for t in np.linspace(0.0, 1.0, 50):
                cell = cell_of(noon.scenario.grid, a + t * (b - a))
                assert not blocked[cell], (route.uav, a, b)
    again = jaxga.evaluate(noon.scenario, [[p for p in r.points if p] for r in noon.plan.routes],
                           vehicles=[r.vehicle for r in noon.plan.routes])
    assert again.cost == pytest.approx(noon.plan.cost, rel=1e-12)
    assert noon.plan.cost <= noon.former.cost + 1e-9


def test_the_command_writes_the_rest_of_the_day_and_replans_it_again(morning, tmp_path,
                                                                     capsys):
    plan_file, events_file = tmp_path / "plan.json", tmp_path / "events.toml"
    plan_file.write_text(json.dumps(morning.to_dict()))
    events_file.write_text('at = 600.0\nout_of_service = [2]\nremove = [13]\n\n'
                           '[[obstacles]]\nkind = "no_fly"\nmin = [40.0, 55.0, 0.0]\n'
                           'max = [52.0, 70.0, 50.0]\n\n[[points]]\nid = 21\n'
                           'position = [60.0, 20.0, 1.0]\nwindow = [650.0, 760.0]\n'
                           'tolerance = [620.0, 800.0]\nservice = 40.0\n\n[[changes]]\nid = 1\n'
                           'window = [760.0, 900.0]\ntolerance = [720.0, 940.0]\n')
    out = tmp_path / "noon"
    code = main(["replan", str(plan_file), str(events_file), "--scenario", SCENARIO,
                 "--seeds", "2", "--time-limit", "2", "--out", str(out), "--quiet"])
    text = capsys.readouterr().out
    assert code == 0 and "the fleet at 600 s" in text and "UAV 2 is out of service" in text
    for name in ("plan.json", "replan.json", "scenario.toml", "route-map.png",
                 "route-map-before.png"):
        assert (out / name).stat().st_size > 0
    assert main(["export", str(out / "plan.json"), "--format", "csv"]) == 0
    capsys.readouterr()
    with open(out / "waypoints.csv") as f:
        rows = list(csv.DictReader(f))
    flown = json.loads((out / "plan.json").read_text())["routes"]
    firsts = [next(r for r in rows if r["uav"] == str(k + 1)) for k in range(len(flown))]
    for route, first in zip(flown, firsts):  # a UAV in the air resumes where it is
        assert first["event"] == ("resume" if "uav" in route else "takeoff")
        np.testing.assert_allclose([float(first[a]) for a in "xyz"], route["path"][0])
    later = tmp_path / "later.toml"
    later.write_text("at = 700.0\n")
    assert main(["replan", str(out / "plan.json"), str(later), "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["at"] == 700.0 and document["scenario"]["timing"]["start"] == 700.0
    assert {u["label"] for u in document["fleet"]} >= {"UAV 1", "UAV 3"}


@pytest.mark.parametrize("events, message", [
    ({"at": -1.0}, "at: must be at least 0"),
    ({"at": 1.0, "wind": 2}, "wind: unknown key"),
    ({"at": 1.0, "remove": [7, 7]}, r"remove\[1\]: named twice"),
    ({"at": 1.0, "changes": [{"id": 7}]}, r"changes\[0\]: give at least one of window"),
    ({"at": 1.0, "speed": 0.0}, "speed: must be positive"),
])
def test_bad_events_name_the_field(events, message):
    with pytest.raises(ScenarioError, match=message):
        events_from_document(events)


@pytest.mark.parametrize("events, message", [
    ({"at": 600.0, "out_of_service": [4]}, r"out_of_service\[0\]: the plan has 3 route"),
    ({"at": 600.0, "remove": [2]}, r"remove\[0\]: point 2 is inspected"),
    ({"at": 600.0, "remove": [99]}, r"remove\[0\]: no point has id 99"),
    ({"at": 600.0, "points": [{"id": 5, "position": [1.0, 1.0, 1.0], "window": [0.0, 1.0],
                               "service": 1.0}]}, r"points\[0\].id: id 5 is taken"),
    ({"at": 600.0, "speed": {"heavy": 1.0}}, "speed.heavy: the fleet has no such UAV type"),
    ({"at": 600.0, "changes": [{"id": 1, "window": [600.0, 900.0]}]},
     r"changes\[0\] \(id 1\).tolerance: start 667 is after the window's start 600"),
    ({"at": 2000.0}, "nothing to re-plan: every point is inspected, begun or removed"),
])
def test_events_that_do_not_fit_the_plan_name_what_is_wrong(morning, events, message):
    with pytest.raises(ScenarioError, match=message):
        replan(morning, events, scenario=SCENARIO)
