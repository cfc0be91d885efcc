"""The scenario generator and the TOML writer: valid, connected, round-tripping scenarios whose
known plan is feasible under every policy."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

import jaxga
from jaxga.errors import ParameterError
from jaxga.generate import format_routes, generate, scenario_text, write_scenario
from jaxga.grid import cell_of, occupancy, reachable
from jaxga.plan import parse_routes
from jaxga.params import POLICIES
from jaxga.scenario_io import load_scenario, scenario_from_document
from jaxga.toml_text import to_toml

SMALL = (40, 40, 20)  # cells: a small map keeps the shortest-path part of each test well under a second
CASES = [(5, 0), (5, 1), (20, 2), (50, 3)]  # (points, seed)


@pytest.fixture(scope="module")
def small():
    """Generated scenarios on the small map, by (points, seed)."""
    return {case: generate(*case, shape=SMALL) for case in CASES}


@pytest.fixture(scope="module")
def default20():
    """A scenario of 20 points on the default 100 x 100 x 50 m map."""
    return generate(20, 7)


def _all_cases(small, default20):
    return [*small.values(), default20]


def _feasible_everywhere(document, plan):
    """Assert the known plan is feasible, penalty-free and within the fleet under all policies."""
    scenario = scenario_from_document(document)
    assert sorted(i for route in plan for i in route) == scenario.ids.tolist() == list(
        range(1, scenario.n + 1))
    for policy in POLICIES:
        result = jaxga.evaluate(scenario, plan, policy=policy, with_paths=False)
        assert result.feasible, (policy, result.violations)
        assert result.costs["penalty"] < 1e-9
        assert result.uavs == len(plan) <= scenario.fleet.size
        assert max(r.battery for r in result.routes) <= 1.0


@pytest.mark.parametrize("case", CASES)
def test_known_plan_feasible(small, case):
    """The known plan is feasible with zero penalty under wait, no_wait and flexible."""
    _feasible_everywhere(*small[case])


def test_default_map_known_plan_feasible(default20):
    """On the default 100 x 100 x 50 m map too, and the map looks like factory20's."""
    document, plan = default20
    _feasible_everywhere(document, plan)
    grid = document["grid"]
    assert grid["shape"] == [100, 100, 50] and grid["resolution"] == 1.0
    kinds = [ob["kind"] for ob in grid["obstacles"]]
    assert kinds.count("building") >= 3 and 1 <= kinds.count("no_fly") <= 2
    assert any("center" in ob for ob in grid["obstacles"])


def test_documents_are_canonical(small, default20):
    """A document is exactly what its scenario's to_document() gives back."""
    for document, _ in _all_cases(small, default20):
        assert scenario_from_document(document).to_document() == document


def test_toml_round_trip(small, default20, tmp_path):
    """The written file loads to the same scenario (fingerprint) and names the known plan."""
    for k, (document, plan) in enumerate(_all_cases(small, default20)):
        path = write_scenario(tmp_path / f"s{k}.toml", document, plan, comments=["made by a test"])
        text = path.read_text(encoding="utf-8")
        assert tomllib.loads(text) == document
        loaded = load_scenario(path)
        assert loaded.fingerprint() == scenario_from_document(document).fingerprint()
        assert text.startswith("# made by a test\n")
        line = next(x for x in text.splitlines() if x.startswith("# known feasible plan: "))
        assert parse_routes(line.split(": ", 1)[1]) == plan
    assert text == scenario_text(document, plan, comments=["made by a test"])


def test_free_space_connected(small, default20):
    """Every free cell of the map is reachable from the depot, which stands on the ground."""
    for document, _ in _all_cases(small, default20):
        scenario = scenario_from_document(document)
        blocked = occupancy(scenario.grid)
        depot = cell_of(scenario.grid, scenario.depot)
        assert depot[2] == 0
        assert np.array_equal(reachable(blocked, depot), ~blocked)


def test_points_look_like_an_inspection(small):
    """Points sit at ground level and up on walls, roofs and stacks; inspections take 30-60 s;
    windows nest in tolerance windows, a few of them hard."""
    scenario = scenario_from_document(small[(50, 3)].document)
    heights = scenario.positions[:, 2]
    assert np.sum(heights < 3) >= 5 and np.sum(heights > 4) >= 5
    assert len({tuple(p) for p in scenario.positions}) == scenario.n
    assert np.all((scenario.service >= 30) & (scenario.service <= 60))
    widths = scenario.windows[:, 1] - scenario.windows[:, 0]
    assert np.all(widths >= 30) and np.all(widths <= 202)
    hard = np.all(scenario.windows == scenario.tolerances, axis=1)
    assert 0 < hard.sum() < scenario.n // 2


def test_same_seed_same_document(small):
    """The same seed and options give the same document and plan."""
    assert generate(20, 2, shape=SMALL) == small[(20, 2)]


def test_different_seeds_differ(small):
    """Different seeds give different maps and points."""
    a, b = small[(5, 0)].document, small[(5, 1)].document
    assert a["grid"]["obstacles"] != b["grid"]["obstacles"]
    assert [p["position"] for p in a["points"]] != [p["position"] for p in b["points"]]


def test_map_independent_of_point_count():
    """One seed gives the same factory and depot whatever the number of points."""
    a, b = generate(3, 3, shape=SMALL).document, generate(12, 3, shape=SMALL).document
    assert a["grid"] == b["grid"] and a["depot"] == b["depot"]


def test_resolution_and_options():
    """Options apply: half-metre cells keep the map inside the grid, a name and policy are kept."""
    document, plan = generate(15, 4, shape=SMALL, resolution=0.5, route_size=(2, 3),
                              policy="flexible", name="half", spare_uavs=(2, 2))
    scenario = scenario_from_document(document)
    assert scenario.grid.extent == (20.0, 20.0, 10.0)
    assert scenario.name == "half" and scenario.policy == "flexible"
    assert all(len(route) <= 3 for route in plan) and scenario.fleet.size == len(plan) + 2
    _feasible_everywhere(document, plan)


def test_battery_cuts_routes_short():
    """A weak battery cuts routes shorter than route_size asks; the plan still holds."""
    roomy = generate(20, 5, shape=SMALL, route_size=(20, 20), spare_uavs=(0, 0))
    assert len(roomy.plan) == 1
    document, plan = generate(20, 5, shape=SMALL, route_size=(20, 20), cruise_limit=300.0,
                              hover_limit=600.0)
    assert len(plan) > 3
    _feasible_everywhere(document, plan)
    scenario = scenario_from_document(document)
    batteries = [r.battery for r in jaxga.evaluate(scenario, plan, policy="wait").routes]
    assert max(batteries) > 0.6


def test_out_of_reach():
    """A battery too weak for a single point's round trip is refused by name."""
    with pytest.raises(ParameterError, match="out of one battery's reach"):
        generate(5, 0, shape=SMALL, cruise_limit=5.0)


@pytest.mark.parametrize("options, field", [
    ({"points": 0}, "points"),
    ({"seed": -1}, "seed"),
    ({"colour": "red"}, "colour"),
    ({"shape": (10, 40, 20)}, "shape"),
    ({"route_size": (5, 2)}, "route_size"),
    ({"early_slack": (0.0, 10.0)}, "early_slack"),
    ({"service": (30.0, 60.0)}, "service"),
    ({"hard_share": 2.0}, "hard_share"),
    ({"policy": "late"}, "policy"),
    ({"speed": 0}, "speed"),
    ({"points": 2001, "shape": (20, 20, 5)}, "points"),
])
def test_bad_options(options, field):
    """A bad argument is refused, by name, before any shortest-path work."""
    arguments = {"points": 5, "seed": 0, **options}
    with pytest.raises(ParameterError, match=f"generate: {field}:"):
        generate(arguments.pop("points"), arguments.pop("seed"), **arguments)


def test_format_routes():
    """Plans print in the --routes form."""
    assert format_routes([[3, 7], [1, 2]]) == "0-3-7-0;0-1-2-0"


def test_to_toml_round_trips_shipped(factory20):
    """The writer round-trips a shipped scenario's document to the same fingerprint."""
    document = factory20.to_document()
    assert tomllib.loads(to_toml(document)) == document
    assert scenario_from_document(tomllib.loads(to_toml(document))).fingerprint() == \
        factory20.fingerprint()


def test_to_toml_values():
    """Awkward strings, keys and floats survive a round trip exactly."""
    document = {
        "name": 'a "quoted"\\ name\n\twith\x7f\x01 ünïcode',
        "odd key": 1, "": True, "big": 10**30, "neg": -5,
        "floats": [0.1, -0.0, 1e-300, 1e16, 5e-324, 1.7976931348623157e308, math.inf, -math.inf],
        "empty": [], "nested": [[1, 2], ["x"], []],
        "table": {"inner": {"deep": 1.5}, "rows": [{"a": 1}, {"a": 2, "sub": {"b": False}}]},
    }
    text = to_toml(document, comments=["hello"])
    assert tomllib.loads(text) == document
    assert math.isnan(tomllib.loads(to_toml({"x": math.nan}))["x"])
    assert to_toml({"x": np.float64(0.5)}) == "x = 0.5\n"


@pytest.mark.parametrize("value", [None, {1, 2}, [{"a": 1}, 2], np.float32(1.0), np.int64(1)])
def test_to_toml_refuses_other_types(value):
    """Values outside the scenario subset raise TypeError instead of writing bad TOML."""
    with pytest.raises(TypeError):
        to_toml({"x": value})


def test_to_toml_refuses_multiline_comments():
    """A comment cannot smuggle a line break into the file."""
    with pytest.raises(ValueError):
        to_toml({}, comments=["one\nname = 'two'"])
