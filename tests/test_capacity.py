"""Payload capacity: a load per point, a capacity per UAV, a route over it a violation like the
battery, in the scenario document, the oracle, the splits, NNC, the memetic search and the
checks."""

from __future__ import annotations

import copy

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxga
from jaxga.diagnose import diagnose, fleet_lower_bound, route_points_bound
from jaxga.errors import ScenarioError
from jaxga.evaluate import evaluate_indices, penalised_cost
from jaxga.ga.decode import decode, routes_of
from jaxga.ga.instance import make_instance
from jaxga.overrides import with_overrides
from jaxga.params import POLICIES, SPLITS
from jaxga.scenario_io import load_scenario, scenario_from_document
from jaxga.toml_text import to_toml
from jaxga.search.timing import solution_cost
from tests.conftest import random_problem


def _loaded(open20, capacity=30.0, seed=0):
    """factory20-open's document with loads 1..9 and a capacity (default 30: several UAVs)."""
    document = copy.deepcopy(open20.to_document())
    loads = np.random.default_rng(seed).integers(1, 10, open20.n)
    for point, load in zip(document["points"], loads):
        point["load"] = float(load)
    document["fleet"]["capacity"] = capacity
    return scenario_from_document(document)


def test_oracle_names_a_route_over_capacity(rng):
    """A route carrying more than the capacity breaks it by its excess fraction; within it (or
    exactly at it) no violation; the penalty counts it like the battery's."""
    distances, params, ids = random_problem(rng, 4, battery=1e6, slack=50.0, hard_share=0.0)
    params = params.replace(load=np.array([3.0, 4.0, 5.0, 2.0]), capacity=np.float64(7.0))
    within = evaluate_indices(distances, params, [[1, 2], [3, 4]], policy="wait", ids=ids)
    over = evaluate_indices(distances, params, [[1, 2, 3], [4]], policy="wait", ids=ids)
    assert [v.kind for v in within.violations] == [] and [r.load for r in within.routes] == [7, 7]
    (violation,) = over.violations
    assert (violation.kind, violation.route) == ("capacity", 0)
    assert violation.amount == pytest.approx(12 / 7 - 1)
    assert violation.describe() == "route 1: carries 171.4 % of a UAV's capacity"
    assert penalised_cost(over, distances, params) > penalised_cost(within, distances, params)


@pytest.mark.parametrize("policy", POLICIES)
def test_solution_cost_agrees_with_the_oracle_under_capacity(policy):
    """The search's cost of padded routes equals the oracle's penalised cost on random
    solutions whose loads break the capacity in about half the routes or more."""
    rng = np.random.default_rng(5)
    distances, params, ids = random_problem(rng, 12, slack=5.0, fleet=4, capacity_share=0.3)
    inst = make_instance(distances, params)
    cost = jax.jit(jax.vmap(lambda r: solution_cost(r, inst, policy)))
    solutions = np.zeros((100, 4, 12), np.int32)
    for solution in solutions:
        cuts = np.sort(rng.choice(np.arange(1, 12), 3, replace=False))
        for row, part in zip(solution, np.split(rng.permutation(12) + 1, cuts)):
            row[:len(part)] = part
    broken = 0
    for solution, value in zip(solutions, np.asarray(cost(jnp.asarray(solutions)))):
        routes = [[int(x) for x in row if x] for row in solution]
        plan = evaluate_indices(distances, params, routes, policy=policy, ids=ids)
        broken += sum(v.kind == "capacity" for v in plan.violations)
        assert value == pytest.approx(penalised_cost(plan, distances, params), rel=3e-5,
                                      abs=1e-3), routes
    assert broken >= 100


@pytest.mark.parametrize("split", SPLITS)
def test_splits_agree_with_the_oracle_under_capacity(split):
    """Both splits' fitness equals the oracle's penalised cost of the routes they decode to
    when the capacity binds; the optimal split then opens enough routes to respect it."""
    rng = np.random.default_rng(8)
    distances, params, ids = random_problem(rng, 10, slack=50.0, fleet=10, hard_share=0.0,
                                            battery=1e5, capacity_share=0.25)
    decoder = jax.jit(jax.vmap(lambda t: decode(t, make_instance(distances, params), split=split,
                                                policy="wait", max_routes=10)))
    tours = np.stack([rng.permutation(10) for _ in range(64)])
    out = decoder(jnp.asarray(tours))
    over = 0
    for tour, start, cost in zip(tours, np.asarray(out.starts), np.asarray(out.cost)):
        plan = evaluate_indices(distances, params, routes_of(tour, start), policy="wait", ids=ids)
        assert cost == pytest.approx(penalised_cost(plan, distances, params), rel=3e-5, abs=1e-3)
        over += any(v.kind == "capacity" for v in plan.violations)
        assert max(r.load for r in plan.routes) >= 0.5 * float(params.capacity)
    if split == "optimal":  # every point fits a UAV of its own: no plan needs to break it
        assert over == 0


def test_document_round_trip_and_validation(open20, tmp_path):
    """Loads and capacity are read, written back and read again with the same fingerprint; a
    scenario without them writes neither; bad values name the field."""
    scenario = _loaded(open20)
    assert scenario.fleet.capacity == 30.0 and scenario.load.shape == (20,)
    (tmp_path / "loaded.toml").write_text(to_toml(scenario.to_document()))
    again = load_scenario(tmp_path / "loaded.toml")
    assert again.fingerprint() == scenario.fingerprint()
    plain = open20.to_document()
    assert "capacity" not in plain["fleet"] and all("load" not in p for p in plain["points"])
    assert open20.load is None and not open20.loads.any()
    bad = copy.deepcopy(scenario.to_document())
    bad["fleet"]["capacity"] = 0
    with pytest.raises(ScenarioError, match=r"fleet\.capacity: must be positive \(got 0\)"):
        scenario_from_document(bad)
    bad = copy.deepcopy(scenario.to_document())
    bad["points"][3]["load"] = -1.0
    with pytest.raises(ScenarioError, match=r"points\[3\] \(id 4\)\.load: must be at least 0"):
        scenario_from_document(bad)


def test_checks_before_a_run(open20):
    """A point heavier than a UAV can carry is named; the loads bound the fleet from below
    and the points per route from above."""
    scenario = _loaded(open20, capacity=12.0)
    params = jaxga.params_from_scenario(scenario)
    distances = jaxga.flight_map(scenario).distances
    loads = np.sort(params.load)
    assert route_points_bound(params, distances) <= int(np.searchsorted(np.cumsum(loads), 12.0,
                                                                        side="right"))
    assert fleet_lower_bound(params, distances) >= int(np.ceil(params.load.sum() / 12.0))
    heavy = params.replace(load=params.load.copy())
    heavy.load[4] = 13.0
    (finding,) = [f for f in diagnose(heavy, distances, scenario.ids) if f.point is not None]
    assert str(finding) == "point 5: its load 13 exceeds a UAV's capacity 12"


def test_solve_respects_the_capacity(open20):
    """With a capacity that takes more UAVs than the windows do, every run's plan carries at
    most the capacity on each route and is feasible; a capacity swept in one batch gives
    plans for each value. (The memetic search under a capacity: tests/test_solomon.py.)"""
    scenario = _loaded(open20, capacity=40.0)
    result = jaxga.solve(scenario, variant="hybrid", seeds=2,
                         overrides={"capacity": [40.0, 60.0]}, generations=3, population=60)
    for index, capacity in enumerate([40.0, 60.0]):
        for seed in range(2):
            plan = result.plan((index, seed))
            assert plan.feasible, [v.describe() for v in plan.violations]
            assert max(r.load for r in plan.routes) <= capacity
    total = float(scenario.load.sum())
    assert result.uavs[0].min() >= int(np.ceil(total / 40.0))
    with pytest.raises(jaxga.ParameterError, match="parameter 'capacity': must be above 0"):
        with_overrides(jaxga.params_from_scenario(scenario), {"capacity": 0.0})
