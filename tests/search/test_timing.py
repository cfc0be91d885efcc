"""The padded-route cost of jaxga.search.timing against the float64 oracle."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxga.ga.instance import make_instance
from jaxga.params import POLICIES
from jaxga.search.routes import from_split, to_tour
from jaxga.evaluate import evaluate_indices, schedule_route
from jaxga.search.timing import (flexible_starts, ordered_sum, route_costs,
                                 route_costs_and_penalties, solution_cost)
from tests.search.conftest import oracle, problems, route_oracle, rows_of

SLOTS = 12


@functools.cache
def _total(policy):
    return jax.jit(lambda r, inst: solution_cost(r, inst, policy))


@functools.cache
def _costs(policy):
    return jax.jit(jax.vmap(lambda r, inst: route_costs(r, inst, policy), in_axes=(0, None)))


@functools.cache
def _penalties(policy):
    return jax.jit(jax.vmap(lambda r, inst: route_costs_and_penalties(r, inst, policy)[1],
                            in_axes=(0, None)))


def _random_solution(rng, n, rows, slots):
    """A random partition of a random order of the points into at most ``rows`` routes of at
    most ``slots`` points, as padded rows (some empty)."""
    while True:
        cuts = np.sort(rng.choice(np.arange(1, n), rng.integers(1, rows), replace=False))
        parts = np.split(rng.permutation(n) + 1, cuts)
        if max(map(len, parts)) <= slots:
            break
    out = np.zeros((rows, slots), np.int32)
    for r, part in zip(rng.permutation(rows), parts):
        out[r, : len(part)] = part
    return out


@pytest.mark.parametrize("policy", POLICIES)
@pytest.mark.parametrize("name", ["factory20-open", "factory20"])
def test_route_cost_equals_oracle(scenarios, name, policy):
    """Every route of 64 random padded solutions (lengths 1..L, feasible and infeasible, under
    random parameter overrides) costs what the oracle says, with the window penalties the
    oracle counts in it, and so does each whole solution with its fleet penalty."""
    scenario = scenarios[name]
    rng = np.random.default_rng(17)
    feasible_routes = 0
    for distances, params in problems(scenario, rng, 4):
        solutions = np.stack([_random_solution(rng, 20, 6, SLOTS) for _ in range(16)])
        inst = make_instance(distances, params)
        costs = np.asarray(_costs(policy)(jnp.asarray(solutions), inst))
        penalties = np.asarray(_penalties(policy)(jnp.asarray(solutions), inst))
        for solution, cost, penalty in zip(solutions, costs, penalties):
            for row, c, pen in zip(solution, cost, penalty):
                route = [int(x) for x in row if x > 0]
                reference = route_oracle(distances, params, route, policy, scenario.node_ids)
                feasible_routes += 0 < reference < float(inst.weight)
                assert c == pytest.approx(reference, rel=3e-5, abs=1e-3), route
                penalised = route and evaluate_indices(
                    distances, params, [route], policy=policy,
                    ids=scenario.node_ids).costs["penalty"]
                assert pen == pytest.approx(penalised or 0.0, rel=3e-5, abs=1e-3), route
            total = float(_total(policy)(jnp.asarray(solution), inst))
            assert total == pytest.approx(
                oracle(distances, params, rows_of(solution), policy, scenario.node_ids),
                rel=3e-5, abs=1e-3)
    assert 0 < feasible_routes < 4 * 16 * 6


@pytest.mark.parametrize("name", ["factory20-open", "factory20"])
def test_flexible_starts_are_the_oracles_schedule(scenarios, name):
    """The starts the move estimates read under ``flexible`` are those of the oracle's
    schedule (the earliest optimal one, or the wait schedule where no schedule fits the
    tolerance windows), on random routes under random overrides."""
    scenario = scenarios[name]
    rng = np.random.default_rng(23)
    starts = jax.jit(jax.vmap(flexible_starts, in_axes=(0, None)))
    for distances, params in problems(scenario, rng, 4):
        routes = np.zeros((32, SLOTS), np.int32)
        for row in routes:
            size = rng.integers(1, SLOTS + 1)
            row[:size] = rng.permutation(20)[:size] + 1
        got = np.asarray(starts(jnp.asarray(routes), make_instance(distances, params)))
        for row, times in zip(routes, got):
            nodes = [int(x) for x in row if x > 0]
            route, _ = schedule_route(nodes, distances, params, "flexible", scenario.node_ids)
            want = [visit.start for visit in route.schedule]
            np.testing.assert_allclose(times[: len(nodes)], want, rtol=1e-6, atol=2e-3)


def test_tour_round_trip():
    """from_split then to_tour gives back the tour and its route starts."""
    rng = np.random.default_rng(2)
    for _ in range(50):
        tour = rng.permutation(15)
        starts = np.zeros(15, bool)
        starts[0] = True
        starts[rng.choice(np.arange(1, 15), 3, replace=False)] = True
        if np.diff(np.flatnonzero(np.append(starts, True))).max() > 6:
            continue
        routes = from_split(jnp.asarray(tour), jnp.asarray(starts), 5, 6)
        back, back_starts = to_tour(routes, 15)
        assert (np.asarray(back) == tour).all() and (np.asarray(back_starts) == starts).all()


def test_a_solutions_total_is_the_same_in_any_batch():
    """The total over a solution's routes adds in one order whatever the batch: vmapped over
    1280 solutions it equals each solution's total alone, bit for bit (a plain XLA sum over
    the routes did not: it changed the last bits of a memetic run's costs in batches of 80
    runs), and it is the sum."""
    rng = np.random.default_rng(3)
    costs = jnp.asarray(rng.uniform(0, 400, (1280, 6)).astype(np.float32))
    batched = jax.jit(jax.vmap(ordered_sum))
    together = np.asarray(batched(costs))
    alone = np.array([np.asarray(batched(costs[k:k + 1]))[0] for k in range(0, 1280, 40)])
    np.testing.assert_array_equal(together[::40], alone)
    np.testing.assert_allclose(together, np.asarray(costs, np.float64).sum(axis=1), rtol=1e-6)
