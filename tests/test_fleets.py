"""Several security centres and UAV types: the scenario document, the oracle, the engine's
rows, the memetic solver, and the commands that take such plans (docs/scenarios.md, "Several
centres and UAV types")."""

import csv
import json
import tomllib

import numpy as np
import pytest

import jaxga
from jaxga.cli import main
from jaxga.errors import ParameterError, RouteError, ScenarioError
from jaxga.evaluate import (assign_uavs, evaluate, evaluate_routes,
                            penalised_cost)
from jaxga.ga.instance import make_instance
from jaxga.overrides import with_overrides
from jaxga.params import params_from_scenario
from jaxga.plan import vehicles_from_plan
from jaxga.scenario_io import scenario_from_document
from jaxga.toml_text import to_toml
from tests.conftest import assert_rows_priced_as_oracle

TWO_CENTRES = "factory20-two-centres"
SOLVE_OPTIONS = dict(generations=6, population=20)  # small runs of the memetic solver


def line_document(**changes):
    """Two centres 100 m apart on a line, a point near each, and two UAV types: ``slow`` at
    ``a`` and ``fast`` at ``b`` (one each)."""
    document = {
        "name": "line",
        "grid": {"metric": "euclidean"},
        "depots": [{"id": "a", "position": [0.0, 0.0]}, {"id": "b", "position": [100.0, 0.0]}],
        "fleet": {"types": [
            {"name": "slow", "speed": 1.0, "cruise_limit": 1000.0, "hover_limit": 500.0,
             "count": {"a": 1}},
            {"name": "fast", "speed": 2.0, "cruise_limit": 400.0, "hover_limit": 200.0,
             "fixed": 150.0, "flight_per_m": 0.01, "hover_per_s": 0.005, "count": {"b": 1}},
        ]},
        "costs": {"fixed": 100.0, "flight_per_m": 0.002, "hover_per_s": 0.001,
                  "early_per_s": 0.5, "late_per_s": 10.0},
        "points": [
            {"id": 1, "position": [10.0, 0.0], "window": [0.0, 1000.0], "service": 10.0},
            {"id": 2, "position": [90.0, 0.0], "window": [0.0, 1000.0], "service": 10.0},
        ],
    }
    document.update(changes)
    return document


def line_scenario(**changes):
    return scenario_from_document(line_document(**changes))


def test_each_route_flies_from_its_centre_with_its_type():
    scenario = line_scenario()
    plan = evaluate(scenario, [[1], [2]], vehicles=[("a", "slow"), ("b", "fast")])
    assert plan.feasible
    slow, fast = plan.routes
    # slow: 10 m out and back at 1 m/s, 10 s of inspection; fast: 10 m each way at 2 m/s
    assert (slow.distance, slow.flight_s, slow.depart, slow.return_) == (20.0, 20.0, 0.0, 30.0)
    assert (fast.distance, fast.flight_s, fast.depart, fast.return_) == (20.0, 10.0, 0.0, 20.0)
    assert slow.battery == pytest.approx(20 / 1000 + 10 / 500)
    assert fast.battery == pytest.approx(10 / 400 + 10 / 200)
    assert (slow.centre, slow.uav_type, fast.centre, fast.uav_type) == ("a", "slow", "b", "fast")
    # fixed: 100 ([costs]) + 150 (fast's own); flight 0.002 x 20 + 0.01 x 20; hover 0.001 x 10
    # + 0.005 x 10
    assert plan.costs["fixed"] == 250.0
    assert plan.costs["flight"] == pytest.approx(0.04 + 0.2)
    assert plan.costs["hover"] == pytest.approx(0.01 + 0.05)
    np.testing.assert_allclose(slow.path[[0, -1]], [[0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(fast.path[[0, -1]], [[100.0, 0.0], [100.0, 0.0]])


def test_a_route_from_the_far_centre_flies_further():
    plan = evaluate(line_scenario(), [[1], [2]], vehicles=[("b", "fast"), ("a", "slow")])
    assert [r.distance for r in plan.routes] == [180.0, 180.0]
    assert [r.flight_s for r in plan.routes] == [90.0, 180.0]
    assert plan.feasible and plan.costs["flight"] == pytest.approx(0.01 * 180 + 0.002 * 180)


def test_stationed_counts_and_allowed_types_are_violations():
    scenario = line_scenario()
    plan = evaluate(scenario, [[1], [2]], vehicles=[("a", "slow"), ("a", "slow")])
    (v,) = plan.violations
    assert (v.kind, v.amount, v.route) == ("stationed", 1.0, 1)
    assert "more UAV(s) of its type than its centre has" in v.describe()

    document = line_document()
    document["points"][1]["types"] = ["fast"]
    plan = evaluate(scenario_from_document(document), [[1, 2]], vehicles=[("a", "slow")])
    (v,) = plan.violations
    assert (v.kind, v.point, v.route) == ("type", 2, 0)
    assert evaluate(scenario_from_document(document), [[1, 2]],
                    vehicles=[("b", "fast")]).feasible


def test_routes_must_name_their_centre_and_type_where_there_are_several():
    scenario = line_scenario()
    with pytest.raises(RouteError, match="route 1 names no centre; the scenario has 2 \\(a, b\\)"):
        evaluate(scenario, [[1, 2]])
    with pytest.raises(RouteError, match="route 2 names UAV type 'quick'"):
        evaluate(scenario, [[1], [2]], vehicles=[("a", "slow"), ("b", "quick")])
    with pytest.raises(RouteError, match="1 \\(centre, type\\) pair\\(s\\) for 2 routes"):
        evaluate(scenario, [[1], [2]], vehicles=[("a", "slow")])
    # one centre: a route may leave it out
    one_doc = line_document(depots=[{"id": "a", "position": [0.0, 0.0]}])
    one_doc["fleet"]["types"][1]["count"] = {"a": 1}
    one = scenario_from_document(one_doc)
    plan = evaluate(one, [[1, 2]], vehicles=[(None, "fast")])
    assert (plan.routes[0].centre, plan.routes[0].uav_type) == ("a", "fast")
    assert plan.routes[0].distance == 180.0  # 0 -> 10 -> 90 -> 0


def test_each_type_has_its_own_parameters():
    """NAME@TYPE sets a type's number (the first type's also the scalars the engine shares);
    the name alone, the fleet, a type's name elsewhere and unknown types are refused."""
    scenario = line_scenario()
    base = params_from_scenario(scenario)
    types = scenario.type_names
    quick = with_overrides(base, {"speed@fast": 4.0, "energy_scale@fast": 2.0}, types)
    plan = evaluate(scenario, [[1], [2]], vehicles=[("a", "slow"), ("b", "fast")],
                    params=quick)
    assert [r.flight_s for r in plan.routes] == [20.0, 5.0]  # fast: 20 m at 4 m/s
    assert plan.costs["flight"] == pytest.approx(0.002 * 20 + 0.02 * 20)
    assert float(quick.speed) == 1.0  # slow's, the first type's
    slow = with_overrides(base, {"speed@slow": 0.5}, types)
    assert float(slow.speed) == 0.5 and list(slow.vehicles.speed) == [0.5, 2.0]
    for overrides, message in [
        ({"speed": 3.0}, "parameter 'speed': the scenario's UAV types \\(slow, fast\\) set it "
                         "each for itself; name one, as speed@slow"),
        ({"fleet": 3}, "parameter 'fleet': the UAV types' counts at the centres set the fleet"),
        ({"penalty_scale@fast": 2.0}, "penalty_scale is the same for every UAV type"),
        ({"speed@quick": 2.0}, "no UAV type 'quick' \\(types: slow, fast\\)"),
        ({"speed@fast": -1.0}, "parameter 'speed@fast': must be above 0"),
    ]:
        with pytest.raises(ParameterError, match=message):
            with_overrides(base, overrides, types)
    with pytest.raises(ParameterError, match="the scenario has one type"):
        with_overrides(params_from_scenario(jaxga.load_scenario("factory20-open")),
                       {"speed@quad": 1.0})
    with pytest.raises(ParameterError, match="give the scenario's UAV type names"):
        with_overrides(base, {"speed@fast": 1.0})
    # one type at two centres: the plain name is that type's, in the scalars and the rows
    document = line_document()
    document["fleet"]["types"] = document["fleet"]["types"][:1]
    document["fleet"]["types"][0]["count"] = {"a": 1, "b": 1}
    one = scenario_from_document(document)
    faster = with_overrides(params_from_scenario(one), {"speed": 2.0}, one.type_names)
    assert float(faster.speed) == 2.0 and list(faster.vehicles.speed) == [2.0]
    plan = evaluate(one, [[1], [2]], vehicles=[("a", None), ("b", None)], params=faster)
    assert [r.flight_s for r in plan.routes] == [10.0, 10.0]
    assert evaluate(scenario, [[1], [2]], vehicles=[("a", "slow"), ("b", "fast")],
                    params=with_overrides(base, {"penalty_scale": 2.0}, types)).feasible


def test_one_named_centre_and_type_is_the_single_fleet_of_today():
    """A [[depots]] / [[fleet.types]] document of one of each gives the engine what the
    classic document gives: the same parameters and distances (the solver takes it)."""
    classic = jaxga.load_scenario("factory20-open")
    document = classic.to_document()
    fleet = document.pop("fleet")
    document["depots"] = [{"id": "gate", "position": document.pop("depot")["position"]}]
    document["fleet"] = {"types": [{"name": "quad", "speed": fleet["speed"],
                                    "cruise_limit": fleet["cruise_limit"],
                                    "hover_limit": fleet["hover_limit"],
                                    "count": {"gate": fleet["size"]}}]}
    named = scenario_from_document(document)
    named.require_single_fleet("the solver")
    assert not named.mixed and named.named
    jax_params = params_from_scenario(named)
    for name, value in params_from_scenario(classic).arrays().items():
        np.testing.assert_array_equal(jax_params[name], value)
    np.testing.assert_array_equal(jaxga.flight_map(named).distances,
                                  jaxga.flight_map(classic).distances)
    routes = [[2, 16, 18, 8, 17], [14, 5, 11, 19, 7, 10, 20, 1], [15, 12, 6, 9, 3, 4, 13]]
    a, b = evaluate(classic, routes), evaluate(named, routes)
    assert a.cost == b.cost and a.violations == b.violations
    assert (b.routes[0].centre, b.routes[0].uav_type) == ("gate", "quad")
    assert "centre" not in a.to_dict()["routes"][0]
    assert b.to_dict()["routes"][0]["centre"] == "gate"


def test_the_shipped_two_centre_scenario_reads_and_round_trips():
    s = jaxga.load_scenario(TWO_CENTRES)
    assert s.centre_ids == ("west", "east") and s.type_names == ("quad-s", "quad-l")
    assert s.mixed and s.fleet.size == 6
    assert [t.count for t in s.uav_types] == [{"west": 3, "east": 1}, {"east": 2}]
    assert s.node_positions.shape == (s.n + 2, 3)
    assert s.node_labels[0] == "centre west" and s.node_labels[-1] == "centre east"
    assert s.centre_node(1) == s.n + 1
    assert [i for i, k in zip(s.ids, s.point_types) if k] == [6, 16]
    again = scenario_from_document(tomllib.loads(to_toml(s.to_document())))
    assert again.fingerprint() == s.fingerprint()
    fm = jaxga.flight_map(s)
    assert fm.distances.shape == (s.n + 2, s.n + 2)
    # the east centre's row: its distances to the points, not the west centre's
    assert fm.distances[s.n + 1, 1] < fm.distances[0, 1]


# The best plan known of the two-centre factory under wait (jaxga, 10 seeds of 60 s; see
# docs/algorithm.md): a paper quadcopter from the west centre, the long-endurance UAV from
# the east.
KNOWN_PLAN = ("west/quad-s: 0-14-2-15-16-7-18-6-10-20-13-17-0; "
              "east/quad-l: 0-5-12-11-19-8-9-3-4-1-0")


def test_the_known_plan_of_the_two_centre_scenario(tmp_path, capsys):
    assert main(["evaluate", TWO_CENTRES, "--routes", KNOWN_PLAN, "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["feasible"] and document["uavs"] == 2
    assert document["costs"]["fixed"] == 250.0  # 100 + 150
    assert document["cost"] == pytest.approx(252.6657, abs=1e-4)
    assert [(r["centre"], r["type"]) for r in document["routes"]] == [
        ("west", "quad-s"), ("east", "quad-l")]
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(document))
    assert vehicles_from_plan(document)[1] == ("east", "quad-l")
    assert main(["evaluate", TWO_CENTRES, "--plan", str(path)]) == 0
    table = capsys.readouterr().out
    assert "centre  type" in table and "east    quad-l  0-5-12-11-19-8-9-3-4-1-0" in table

    assert main(["export", str(path), "--scenario", TWO_CENTRES, "--format", "csv",
                 "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader((tmp_path / "waypoints.csv").open()))
    east = [r for r in rows if r["uav"] == "2"]
    assert {(r["type"], r["depot"]) for r in east} == {("quad-l", "east")}
    assert [float(east[k][c]) for k in (0, -1) for c in "xy"] == [95.5, 62.5, 95.5, 62.5]


def test_the_paper_variants_and_checks_refuse_several_centres_in_one_line(capsys):
    with pytest.raises(ScenarioError, match="not yet supported by the hybrid variant"):
        jaxga.solve(TWO_CENTRES, variant="hybrid")
    with pytest.raises(ScenarioError, match="not yet supported by the feasibility checks"):
        jaxga.check_scenario(jaxga.load_scenario(TWO_CENTRES))
    assert main(["solve", TWO_CENTRES, "--variant", "sga"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the memetic variant, evaluate and export take" in err
    assert main(["info", TWO_CENTRES]) == 0
    out = capsys.readouterr().out
    assert "centre     east: [95.0, 62.0, 0.0]" in out and "type       quad-l: 2 UAVs" in out


def test_a_sweep_over_a_types_speed(tmp_path):
    """speed@quad-l as a swept parameter: each setting's plan flies its own speed, and the
    setting's parameters reach the oracle's plan (the plan document reads back the same)."""
    s = jaxga.sweep(TWO_CENTRES, {"speed@quad-l": [1.2, 2.4]}, seeds=1,
                    **SOLVE_OPTIONS)  # the program of the solver's test: compiled once
    assert [row["params"] for row in s.settings()] == [{"speed@quad-l": 1.2},
                                                       {"speed@quad-l": 2.4}]
    for k, want in enumerate([1.2, 2.4]):
        plan = s.result.plan(k)
        for route in plan.routes:
            speed = route.distance / route.flight_s
            assert speed == pytest.approx(want if route.uav_type == "quad-l" else 0.8)
    with pytest.raises(ParameterError, match="parameter 'fleet'"):
        jaxga.solve(TWO_CENTRES, overrides={"fleet": 3})


def test_routes_get_the_uavs_of_least_cost():
    scenario = line_scenario()
    p = params_from_scenario(scenario)
    fm = jaxga.flight_map(scenario)
    # point 1 by centre a, point 2 by centre b: each route near its own centre's UAV
    assert assign_uavs(scenario, fm.distances, p, [[2], [1]], "wait") == [("b", "fast"),
                                                                       ("a", "slow")]
    plan = evaluate_routes(scenario, fm.distances, p, [[2], [1]], policy="wait")
    assert [r.distance for r in plan.routes] == [20.0, 20.0] and plan.feasible
    # three routes for two UAVs: the third flies as the first UAV, beyond its count
    plan = evaluate_routes(scenario, fm.distances, p, [[1], [2], [1]], policy="wait")
    assert "stationed" in {v.kind for v in plan.violations}


@pytest.mark.parametrize("policy", ["wait", "no_wait", "flexible"])
def test_the_engine_flies_each_row_as_the_oracle_flies_its_uav(policy):
    """Random routes in random rows: the JAX cost of each route, flown by its row's UAV
    (centre, type, barred points), equals the oracle's penalised cost of that route."""
    scenario = jaxga.load_scenario(TWO_CENTRES)
    base = with_overrides(params_from_scenario(scenario),  # a type's own numbers, swept
                          {"speed@quad-l": 1.5, "energy_scale@quad-l": 2.0,
                           "cruise_limit@quad-s": 2000.0}, scenario.type_names)
    assert_rows_priced_as_oracle(scenario, base, policy, 7)


def test_the_memetic_solver_plans_several_centres_and_types(tmp_path, capsys):
    """One batched solve of the two-centre factory: every run's plan is feasible and names
    its routes' centres and types; the plan document reads back to the same cost; a run
    alone gives the batch's result, bit for bit."""
    both = jaxga.solve(TWO_CENTRES, seeds=2, **SOLVE_OPTIONS)
    assert all(p.feasible for p in both.plans)
    plan = both.plan()
    kinds = {(r.centre, r.uav_type) for r in plan.routes}
    assert kinds <= {("west", "quad-s"), ("east", "quad-s"), ("east", "quad-l")}
    assert plan.cost <= 302.0  # at least as good as three paper quadcopters from west
    alone = jaxga.solve(TWO_CENTRES, seeds=[1], **SOLVE_OPTIONS)
    np.testing.assert_array_equal(alone.best_history[0], both.best_history[1])
    assert alone.plans[0].cost == both.plans[1].cost

    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan.to_dict()))
    assert main(["evaluate", TWO_CENTRES, "--plan", str(path), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["cost"] == pytest.approx(plan.cost, rel=1e-12)
    assert [r["type"] for r in again["routes"]] == [r.uav_type for r in plan.routes]


@pytest.mark.parametrize("change, message", [
    (lambda d: d.update(depot={"position": [0.0, 0.0]}), "give one \\[depot\\] or an array"),
    (lambda d: d["depots"].append({"id": "a", "position": [5.0, 5.0]}),
     "depots\\[2\\].id: duplicate centre id"),
    (lambda d: d["depots"][1].update(position=[1.0, 2.0, 3.0]),
     "depots\\[1\\] \\(b\\).position: expected an array of 2 numbers"),
    (lambda d: d["fleet"]["types"][0]["count"].update(c=1),
     "fleet.types\\[0\\] \\(slow\\).count.c: unknown key \\(allowed here: a, b\\)"),
    (lambda d: d["fleet"]["types"][1].update(name="slow"),
     "fleet.types\\[1\\].name: duplicate UAV type name"),
    (lambda d: d["fleet"]["types"][1].update(speed=0),
     "fleet.types\\[1\\] \\(fast\\).speed: must be positive"),
    (lambda d: [t.update(count={}) for t in d["fleet"]["types"]],
     "at least one UAV must stand at a centre"),
    (lambda d: d["fleet"].update(size=3), "fleet.size: unknown key \\(allowed here: types\\)"),
    (lambda d: d["points"][0].update(types=["quick"]),
     "points\\[0\\] \\(id 1\\).types\\[0\\]: must be one of 'slow', 'fast'"),
    (lambda d: d["points"][0].update(types=[]), "name at least one UAV type"),
    (lambda d: d["points"][0].update(types=["slow", "slow"]), "names a type twice"),
])
def test_bad_documents_name_the_field(change, message):
    document = line_document()
    change(document)
    with pytest.raises(ScenarioError, match=message):
        scenario_from_document(document)


def test_point_types_need_named_types_and_a_matrix_one_centre():
    classic = jaxga.load_scenario("factory20-open").to_document()
    classic["points"][0]["types"] = ["quad"]
    with pytest.raises(ScenarioError, match="the fleet has no \\[\\[fleet.types\\]\\] to name"):
        scenario_from_document(classic)
    document = line_document()
    del document["grid"]
    document["distances"] = [[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]]
    with pytest.raises(ScenarioError, match="a given distances matrix has one centre"):
        scenario_from_document(document)


def test_generated_factories_with_centres_and_types(tmp_path, capsys):
    """jaxga generate --depots --types: the one-type factory of the same seed with centres
    on free ground cells apart, the other types faster and dearer, and the known plan
    (c1/t1) still feasible under every policy; one centre and one type stay the document of
    today."""
    from jaxga.generate import generate
    from jaxga.grid import cell_of, occupancy

    plain = generate(12, 4, shape=(40, 40, 10))
    assert generate(12, 4, shape=(40, 40, 10), depots=1, types=1) == plain
    mixed = generate(12, 4, shape=(40, 40, 10), depots=3, types=2)
    assert mixed.plan == plain.plan and mixed.document["points"][0]["window"] == \
        plain.document["points"][0]["window"]
    scenario = scenario_from_document(mixed.document)
    assert scenario.centre_ids == ("c1", "c2", "c3") and scenario.type_names == ("t1", "t2")
    assert scenario.name == plain.document["name"] + "-c3t2"
    np.testing.assert_array_equal(scenario.depot, plain.document["depot"]["position"])
    blocked = occupancy(scenario.grid)
    cells = {cell_of(scenario.grid, c.position) for c in scenario.centres}
    assert len(cells) == 3 and not any(blocked[c] for c in cells)
    slow, fast = scenario.uav_types
    assert slow.count["c1"] == plain.document["fleet"]["size"] and fast.speed > slow.speed
    assert fast.fixed > scenario.costs.fixed and fast.cruise_limit > slow.cruise_limit
    for policy in ("wait", "no_wait", "flexible"):
        plan = evaluate(scenario, mixed.plan, policy=policy,
                        vehicles=[("c1", "t1")] * len(mixed.plan))
        assert plan.feasible, policy

    out = tmp_path / "g.toml"
    assert main(["generate", "--points", "12", "--seed", "4", "--depots", "2", "--types",
                 "2", "--out", str(out)]) == 0
    line = next(x for x in out.read_text().splitlines() if x.startswith("# known feasible"))
    capsys.readouterr()
    assert main(["evaluate", str(out), "--routes", line.split(": ", 1)[1]]) == 0
    assert main(["generate", "--points", "4", "--types", "9", "--out", str(out)]) == 2
    assert "types: expected an integer from 1 to 8 (got 9)" in capsys.readouterr().err


def test_the_weight_covers_the_dearest_type_and_names_stay_parseable():
    """A type dearer than the first: every feasible plan still ranks above every infeasible
    one (the weight bounds the dearest type's costs). Names that would break the CENTRE/TYPE:
    form of routes are refused, as is a plain [fleet] for several centres."""
    document = line_document()
    document["fleet"]["types"][1]["fixed"] = 1000.0
    document["points"][1]["types"] = ["fast"]
    scenario = scenario_from_document(document)
    fm = jaxga.flight_map(scenario)
    p = params_from_scenario(scenario)
    good = evaluate(scenario, [[1], [2]], vehicles=[("a", "slow"), ("b", "fast")])
    bad = evaluate(scenario, [[1, 2]], vehicles=[("a", "slow")])
    assert good.feasible and not bad.feasible
    assert penalised_cost(good, fm.distances, p) < penalised_cost(bad, fm.distances, p)
    assert make_instance(fm.distances, p).weight > 1000.0
    for change, message in [
        (lambda d: d["depots"][0].update(id="a/b"), "depots\\[0\\].id: may not hold '/'"),
        (lambda d: d["fleet"]["types"][0].update(name="s;1"),
         "fleet.types\\[0\\].name: may not hold"),
        (lambda d: d.update(fleet={"size": 2, "speed": 1.0, "cruise_limit": 10.0,
                                   "hover_limit": 10.0}),
         "fleet: with several \\[\\[depots\\]\\], give \\[\\[fleet.types\\]\\]"),
    ]:
        document = line_document()
        change(document)
        with pytest.raises(ScenarioError, match=message):
            scenario_from_document(document)
