"""Plans exported for flight software: waypoint CSV, GeoJSON (RFC 7946), QGroundControl."""

from __future__ import annotations

import csv
import json
import math

import geojson
import numpy as np
import pytest

import jaxga
from jaxga.cli import main
from jaxga.errors import JaxgaError
from jaxga.export import Origin, export, flight_rows, qgc_plans
from jaxga.export import geojson as to_geojson
from jaxga.grid import Box, occupancy

ROUTES = [[2, 16, 18, 8, 17], [14, 5, 11, 19, 7, 10, 20, 1], [15, 12, 6, 9, 3, 4, 13]]
ORIGIN = Origin(31.2304, 121.4737, 4.0)


@pytest.fixture(scope="module")
def planned(factory20):
    fm = jaxga.flight_map(factory20)
    return jaxga.evaluate(factory20, ROUTES, flight_map=fm), factory20, fm


def _local(origin: Origin, lon, lat, alt):
    """Inverse of Origin.geodetic: local metres."""
    north, east = origin.radii()
    return np.array([math.radians(lon - origin.lon) * east,
                     math.radians(lat - origin.lat) * north, alt - origin.alt])


def test_origin_radii_are_the_wgs84_degree_lengths():
    """Metres per degree of latitude and of longitude at 45 degrees and at the equator, as
    published for WGS84 (111,131.78 / 78,846.84 and 110,574.28 / 111,319.49 m)."""
    for lat, expected in [(45.0, (111131.78, 78846.84)), (0.0, (110574.28, 111319.49))]:
        per_degree = np.array(Origin(lat, 10.0, 0.0).radii()) * math.pi / 180
        np.testing.assert_allclose(per_degree, expected, atol=0.05)
    (lon, lat, alt), = Origin(45.0, 10.0, 4.0).geodetic([[78846.84 / 1000, 111131.78 / 1000]])
    assert (lon, lat, alt) == pytest.approx((10.001, 45.001, 4.0), abs=1e-9)


def test_csv_rows_follow_the_schedule_along_free_cells(planned):
    """Each UAV's rows start with its take-off and end with its landing at the plan's times,
    never go back in time, hold arrive / inspect_start / inspect_end at the schedule's
    times for each of its points in order, fly every leg at the plan's speed, cover the
    route's distance, and lie in free cells."""
    plan, scenario, fm = planned
    rows = flight_rows(plan, scenario, fm)
    blocked = occupancy(scenario.grid)
    speed = float(scenario.fleet.speed)
    for u, route in enumerate(plan.routes):
        mine = [r for r in rows if r["uav"] == u + 1]
        assert mine[0]["event"] == "takeoff" and mine[0]["t"] == pytest.approx(route.depart)
        assert mine[-1]["event"] == "land" and mine[-1]["t"] == pytest.approx(route.return_)
        times = [r["t"] for r in mine]
        assert all(b >= a - 1e-6 for a, b in zip(times, times[1:]))
        for visit in route.schedule:
            events = {r["event"]: r["t"] for r in mine if r["point"] == visit.point}
            assert events == pytest.approx({"arrive": visit.arrival,
                                            "inspect_start": visit.start,
                                            "inspect_end": visit.end})
        visited = [r["point"] for r in mine if r["event"] == "arrive"]
        assert visited == list(route.points[1:-1])
        xyz = np.array([[r["x"], r["y"], r["z"]] for r in mine])
        step = np.linalg.norm(np.diff(xyz, axis=0), axis=1)
        assert step.sum() == pytest.approx(route.distance, rel=1e-6)
        moving = step > 0
        assert np.allclose(step[moving] / np.diff(times)[moving], speed, rtol=1e-4)
        cells = np.floor(xyz / scenario.grid.resolution).astype(int)
        assert not blocked[tuple(cells.T)].any()
    assert {r["type"] for r in rows} == {"default"} and {r["depot"] for r in rows} == {0}


def test_geojson_is_valid_rfc7946_and_places_the_path(planned):
    """The document validates; it has a LineString per route whose positions are the path's
    (back to local metres within a millimetre), a Point per inspection with its schedule,
    the depot, and a closed counter-clockwise Polygon per obstacle."""
    plan, scenario, fm = planned
    doc = to_geojson(plan, scenario, fm, ORIGIN)
    assert geojson.GeoJSON.to_instance(json.loads(json.dumps(doc))).is_valid
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    assert kinds.count("route") == plan.uavs and kinds.count("depot") == 1
    assert kinds.count("inspection") == sum(len(r.schedule) for r in plan.routes)
    assert kinds.count("building") + kinds.count("no_fly") == len(scenario.grid.obstacles)
    lines = [f for f in doc["features"] if f["properties"]["kind"] == "route"]
    for line, route in zip(lines, plan.routes):
        back = np.array([_local(ORIGIN, *c) for c in line["geometry"]["coordinates"]])
        np.testing.assert_allclose(back, route.path, atol=1e-3)
    for f in doc["features"]:
        if f["geometry"]["type"] == "Polygon":
            ring = np.array(f["geometry"]["coordinates"][0])
            assert (ring[0] == ring[-1]).all()
            x, y = ring[:, 0], ring[:, 1]
            assert np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) > 0  # counter-clockwise
        if f["properties"]["kind"] == "inspection":
            p = f["properties"]
            visit = next(v for r in plan.routes for v in r.schedule if v.point == p["point"])
            assert (p["start_s"], p["end_s"], p["penalty"]) == (visit.start, visit.end,
                                                                visit.penalty)


def test_qgc_missions_have_the_published_structure(planned):
    """One .plan per UAV: the QGroundControl keys and versions, MAVLink commands take-off
    (22), waypoints (16), a loiter (19) per inspection holding its length, return to launch
    (20) last; jump ids 1..N; 7 params each; the no-fly boxes as exclusion polygons."""
    plan, scenario, fm = planned
    plans = qgc_plans(plan, scenario, fm, ORIGIN)
    assert len(plans) == plan.uavs
    no_fly = [o for o in scenario.grid.obstacles if o.kind == "no_fly"]
    for doc, route in zip(plans, plan.routes):
        assert doc["fileType"] == "Plan" and doc["version"] == 1
        assert doc["groundStation"] == "QGroundControl"
        mission = doc["mission"]
        assert mission["version"] == 2 and len(mission["plannedHomePosition"]) == 3
        assert mission["cruiseSpeed"] == pytest.approx(float(scenario.fleet.speed))
        items = mission["items"]
        commands = [i["command"] for i in items]
        assert commands[0] == 22 and commands[-1] == 20
        assert set(commands) <= {16, 19, 20, 22}
        assert [i["doJumpId"] for i in items] == list(range(1, len(items) + 1))
        assert all(i["type"] == "SimpleItem" and len(i["params"]) == 7 for i in items)
        loiters = [i["params"][0] for i in items if i["command"] == 19]
        assert loiters == pytest.approx([v.end - v.start for v in route.schedule])
        holds = [i["params"][0] for i in items if i["command"] == 16 and i["params"][0] > 0]
        assert holds == pytest.approx([v.wait for v in route.schedule if v.wait > 0], abs=1e-3)
        # Every position is on the path: back to local metres (altitude above the ground).
        flown = np.array([_local(ORIGIN, i["params"][5], i["params"][4], ORIGIN.alt)[:2]
                          .tolist() + [i["params"][6]] for i in items[:-1]])
        on_path = np.abs(flown[:, None, :] - route.path[None, :, :]).max(axis=2).min(axis=1)
        assert on_path.max() < 1e-3
        fence = doc["geoFence"]
        assert fence["version"] == 2
        assert len(fence["polygons"]) == sum(isinstance(o, Box) for o in no_fly)
        assert all(not p["inclusion"] and len(p["polygon"]) == 4 for p in fence["polygons"])
        assert len(fence["circles"]) == len(no_fly) - len(fence["polygons"])


def test_a_no_fly_zone_that_can_be_flown_over_is_no_geofence(tiny_document):
    tiny_document["grid"]["obstacles"] += [
        {"min": [14.0, 8.0, 0.0], "max": [18.0, 12.0, 5.0], "kind": "no_fly"},
        {"min": [2.0, 15.0, 0.0], "max": [6.0, 18.0, 2.0], "kind": "no_fly"}]
    scenario = jaxga.scenario_io.scenario_from_document(tiny_document)
    fm = jaxga.flight_map(scenario, use_cache=False)
    plan = jaxga.evaluate(scenario, [[1, 2], [3]], flight_map=fm)
    fence = qgc_plans(plan, scenario, fm, ORIGIN)[0]["geoFence"]
    assert len(fence["polygons"]) == 1
    assert [lat for lat, _ in fence["polygons"][0]["polygon"]] == pytest.approx(
        [ORIGIN.lat + math.degrees(y / ORIGIN.radii()[0]) for y in (8.0, 8.0, 12.0, 12.0)])


def test_export_needs_an_origin_for_the_globe(planned, tmp_path):
    plan, scenario, fm = planned
    with pytest.raises(JaxgaError, match="--origin"):
        export(plan, scenario, fm, "geojson", tmp_path)
    assert [p.name for p in export(plan, scenario, fm, "csv", tmp_path)] == ["waypoints.csv"]


def test_cli_export_writes_each_format(planned, tmp_path, capsys):
    """From a plan document (the evaluator's, with --scenario): the CSV's header and rows,
    the GeoJSON and one mission per UAV; a bad origin is one error line naming the option."""
    plan, _, _ = planned
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan.to_dict()))
    base = ["export", str(path), "--scenario", "factory20", "--out", str(tmp_path)]
    assert main(base + ["--format", "csv"]) == 0
    with open(tmp_path / "waypoints.csv") as f:
        table = list(csv.DictReader(f))
    assert list(table[0]) == ["uav", "type", "depot", "x", "y", "z", "t", "event", "point"]
    assert sum(r["event"] == "inspect_start" for r in table) == 20
    assert main(base + ["--format", "geojson", "--origin", "31.2304,121.4737,4"]) == 0
    assert geojson.loads((tmp_path / "plan.geojson").read_text()).is_valid
    assert main(base + ["--format", "qgc", "--origin", "31.2304,121.4737,4"]) == 0
    assert sorted(p.name for p in tmp_path.glob("*.plan")) == ["uav-1.plan", "uav-2.plan",
                                                               "uav-3.plan"]
    capsys.readouterr()
    assert main(base + ["--format", "qgc", "--origin", "north"]) == 2
    assert "--origin" in capsys.readouterr().err


def test_cli_export_uses_the_plans_request(planned, tmp_path, capsys):
    """The scenario and parameters come from the plan's request: a changed scenario is
    refused, a solve of several settings needs --set, and --set's speed is the one flown."""
    plan, scenario, _ = planned
    path = tmp_path / "plan.json"
    base = ["export", str(path), "--format", "csv", "--out", str(tmp_path)]

    def write(request):
        path.write_text(json.dumps({**plan.to_dict(), "request": request}))

    write({"scenario": {"source": "factory20", "fingerprint": "0" * 16}, "params": None})
    assert main(base) == 2 and "changed since" in capsys.readouterr().err
    source = {"source": "factory20", "fingerprint": scenario.fingerprint()}
    write({"scenario": source, "params": [{"speed": 1.5}, {"speed": 3.0}]})
    assert main(base) == 2 and "--set" in capsys.readouterr().err
    assert main(base + ["--set", "speed=1.5"]) == 0
    with open(tmp_path / "waypoints.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["uav"] == "1"]
    xyz = np.array([[float(r[k]) for k in "xyz"] for r in rows])
    t = np.array([float(r["t"]) for r in rows])
    step, dt = np.linalg.norm(np.diff(xyz, axis=0), axis=1), np.diff(t)
    np.testing.assert_allclose(step[step > 0] / dt[step > 0], 1.5, rtol=1e-4)
