"""The JAX route splits against the float64 oracle, and Prins' split against brute force."""

from __future__ import annotations

import functools
import itertools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxga.evaluate import evaluate_indices, penalised_cost
from jaxga.ga.decode import decode, routes_of
from jaxga.ga.instance import make_instance
from jaxga.overrides import with_overrides
from jaxga.params import POLICIES, SPLITS, params_from_scenario
from tests.conftest import random_problem

COMBINATIONS = [(split, policy) for split in SPLITS for policy in POLICIES]


@functools.cache
def _decoder(split, policy, max_routes, max_points=None):
    """A jitted batch decoder; the instance is an argument, so new values do not recompile."""
    return jax.jit(jax.vmap(lambda t, inst: decode(t, inst, split=split, policy=policy,
                                                   max_routes=max_routes, max_points=max_points),
                            in_axes=(0, None)))


def _decode_all(tours, distances, params, split, policy, max_routes, max_points=None):
    out = _decoder(split, policy, max_routes, max_points)(jnp.asarray(tours),
                                                          make_instance(distances, params))
    return np.asarray(out.cost), np.asarray(out.starts)


def _check_against_oracle(tours, distances, params, ids, split, policy, max_routes,
                          max_points=None):
    costs, starts = _decode_all(tours, distances, params, split, policy, max_routes, max_points)
    feasible = 0
    for tour, start, cost in zip(tours, starts, costs):
        assert start[0], "the first position always starts a route"
        plan = evaluate_indices(distances, params, routes_of(tour, start), policy=policy, ids=ids)
        reference = penalised_cost(plan, distances, params)
        # float32 start times near 1000 s carry ~1e-4 s of rounding, which theta2 = 16.7
        # yuan/s turns into ~2e-3 yuan per late point; docs/reliability.md promises 1e-4 relative.
        assert cost == pytest.approx(reference, rel=3e-5, abs=1e-3), routes_of(tour, start)
        feasible += plan.feasible
        if split == "optimal":
            assert plan.uavs <= max_routes
            if (max_points or len(tour)) * min(max_routes, int(params.fleet)) >= len(tour):
                assert plan.uavs <= int(params.fleet)
            assert max(len(r) for r in routes_of(tour, start)) <= (max_points or len(tour))
    return feasible


@pytest.mark.parametrize("split,policy", COMBINATIONS)
def test_decoder_equals_oracle_on_factory20(open20, split, policy):
    """On 1000 random tours of factory20-open (and a relaxed copy) the decoder's fitness equals
    the oracle's penalised cost of the routes it decodes to; both feasible and infeasible occur."""
    from jaxga.distances import flight_map

    rng = np.random.default_rng(7)
    distances = flight_map(open20).distances
    base = params_from_scenario(open20)
    relaxed = base.replace(tolerance_start=np.zeros(20), tolerance_end=base.tolerance_end + 900)
    tours = np.stack([rng.permutation(20) for _ in range(500)])
    infeasible_only = _check_against_oracle(tours, distances, base, open20.node_ids, split,
                                            policy, 5)
    some_feasible = _check_against_oracle(tours, distances, relaxed, open20.node_ids, split,
                                          policy, 5)
    assert infeasible_only < 500 and some_feasible > 0


@pytest.mark.parametrize("split,policy", COMBINATIONS)
def test_decoder_equals_oracle_on_random_instances(split, policy):
    """Across random instances (tight and loose windows, small batteries, small fleets) the
    decoder agrees with the oracle."""
    rng = np.random.default_rng(11)
    for n in (3, 9, 15, 9, 15, 3, 15, 9):
        distances, params, ids = random_problem(
            rng, n, slack=float(rng.choice([0.2, 1.0, 5.0])), fleet=int(rng.integers(1, 5)),
            battery=float(rng.choice([300.0, 3000.0])))
        tours = np.stack([rng.permutation(n) for _ in range(64)])
        _check_against_oracle(tours, distances, params, ids, split, policy, 4)
        if split == "optimal":
            _check_against_oracle(tours, distances, params, ids, split, policy, 8, max_points=5)


def _compositions(n, max_parts):
    for parts in range(1, max_parts + 1):
        for cuts in itertools.combinations(range(1, n), parts - 1):
            yield [0, *cuts, n]


@pytest.mark.parametrize("policy", POLICIES)
@pytest.mark.parametrize("max_points", [None, 5])
def test_optimal_split_is_brute_force_minimum(policy, max_points):
    """For small tours, Prins' split equals the minimum over every partition into at most
    min(T, max_routes) routes (under the fleet limit), of at most ``max_points`` points each
    when the split is bounded. (The sizes, batch and bounds of
    test_decoder_equals_oracle_on_random_instances: its compiled decoders serve here; the
    first tours of each batch are checked.)"""
    rng = np.random.default_rng(3)
    max_routes = 4 if max_points is None else 8
    beyond_fleet = 0  # tours whose least cost needs more routes than the fleet
    # A fleet of 1 with 9 points and routes of at most 5: only penalised partitions.
    for n, fleet in ((3, 2), (9, 1), (9, 3), (3, 1), (9, 2), (9, 1)):
        distances, params, ids = random_problem(rng, n, slack=float(rng.choice([0.3, 2.0])),
                                                fleet=fleet)
        tours = np.stack([rng.permutation(n) for _ in range(64)])
        costs, _ = _decode_all(tours, distances, params, "optimal", policy, max_routes,
                               max_points)
        for tour, cost in zip(tours[:6], costs):
            def least(parts):
                return min((penalised_cost(evaluate_indices(
                    distances, params, [list(tour[a:b] + 1) for a, b in zip(cut[:-1], cut[1:])],
                    policy=policy, ids=ids), distances, params)
                    for cut in _compositions(n, parts) if max(np.diff(cut)) <= (max_points or n)),
                    default=np.inf)

            best = least(min(max_routes, int(params.fleet)))
            if not np.isfinite(best):  # no partition within the fleet: the penalised ones
                beyond_fleet += 1
                best = least(max_routes)
            assert cost == pytest.approx(best, rel=3e-5, abs=1e-3)
    assert beyond_fleet or max_points is None  # the bounded split is checked beyond the fleet


def test_infeasible_ranks_below_feasible(open20):
    """Every infeasible tour's fitness exceeds every feasible tour's, under extreme settings."""
    from jaxga.distances import flight_map

    rng = np.random.default_rng(5)
    distances = flight_map(open20).distances
    for overrides in [{}, {"fixed": 1e5}, {"penalty_scale": 50.0, "speed": 3.0}]:
        params = with_overrides(params_from_scenario(open20), overrides)
        params = params.replace(tolerance_start=np.zeros(20),
                                tolerance_end=params.tolerance_end + 250)
        tours = np.stack([rng.permutation(20) for _ in range(300)])
        costs, starts = _decode_all(tours, distances, params, "optimal", "wait", 5)
        feasible = np.array([
            evaluate_indices(distances, params, routes_of(t, s), policy="wait",
                             ids=open20.node_ids).feasible for t, s in zip(tours, starts)])
        assert feasible.any() and not feasible.all()
        assert costs[feasible].max() < costs[~feasible].min()
