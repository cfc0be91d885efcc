"""Education by local search against the oracle."""

from __future__ import annotations

import functools

import chex
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxga.ga.decode import split_optimal
from jaxga.ga.instance import make_instance
from jaxga.search.local_search import local_search
from jaxga.search.neighbours import neighbours
from jaxga.search.routes import from_split
from jaxga.search.timing import route_costs, total_cost
from tests.search.conftest import oracle, problems, rows_of

MAX_ROUTES, SLOTS = 4, 12


def _split(tours, inst, policy="wait"):
    """The optimal splits (C, R, L) of ``tours`` (C, n)."""
    def one(tour):
        split = split_optimal(tour, inst, policy, MAX_ROUTES, max_points=SLOTS)
        return from_split(tour, split.starts, MAX_ROUTES + 1, SLOTS)

    return jax.vmap(one)(tours)


@functools.cache
def _educate(policy):
    def educate(tours, inst):
        routes = _split(tours, inst, policy)
        return routes, local_search(routes, inst, neighbours(inst, 6), policy, MAX_ROUTES, 40,
                                    screen=4, wide=None if policy == "wait" else 16, lanes=3)

    return jax.jit(educate)


@pytest.mark.parametrize("policy", ["wait", "flexible"])
def test_local_search_is_exact_and_never_worse(scenarios, policy):
    """From split random tours (screened search; under flexible with the deep sweep), the
    educated solution's reported cost equals the oracle's cost of its routes, is never above
    the oracle's cost of the input, uses at most max_routes routes of at most L points, and
    covers every point once."""
    rng = np.random.default_rng(4)
    improved = 0
    for name in ("factory20-open", "factory20"):
        scenario = scenarios[name]
        for distances, params in problems(scenario, rng, 2):
            tours = jnp.asarray(np.stack([rng.permutation(20) for _ in range(8)]), jnp.int32)
            start, out = jax.tree.map(np.asarray, _educate(policy)(
                tours, make_instance(distances, params)))
            for before, after, cost in zip(start, out.routes, out.cost):
                assert sorted(x for x in after.ravel() if x) == list(range(1, 21))
                assert len(rows_of(after)) <= MAX_ROUTES
                reference = oracle(distances, params, rows_of(after), policy, scenario.node_ids)
                assert cost == pytest.approx(reference, rel=3e-5, abs=1e-3)
                initial = oracle(distances, params, rows_of(before), policy, scenario.node_ids)
                assert reference <= initial * (1 + 1e-6) + 1e-3
                improved += reference < initial - 1e-3
    assert improved > 8


def _problem(scenario, seed: int, count: int):
    """A random problem of ``scenario`` (float64 distances and parameters, its instance, 6
    granular neighbours) and ``count`` random tours of its 20 points."""
    rng = np.random.default_rng(seed)
    distances, params = problems(scenario, rng, 1)[0]
    inst = make_instance(distances, params)
    tours = jnp.asarray(np.stack([rng.permutation(20) for _ in range(count)]), jnp.int32)
    return (distances, params), inst, neighbours(inst, 6), tours


def test_the_search_stops_local_optimal_among_the_wide_candidates(scenarios):
    """Under flexible (screen 4, wide 16), an education that stopped before its move cap has
    no improving move among the 16 best-ranked of any kind: the deep sweep looked at them
    all (pricing them now, at once, finds none)."""
    from jaxga.search.local_search import EPSILON, candidates
    from jaxga.search.moves import price
    from jaxga.search.timing import route_costs, solution_cost

    policy = "flexible"
    _, inst, near, tours = _problem(scenarios["factory20-open"], 11, 8)
    _, out = _educate(policy)(tours, inst)

    @jax.jit
    def best_gain(routes):
        wide = candidates(routes, inst, near, policy, MAX_ROUTES, 16)
        gain = price(routes, route_costs(routes, inst, policy), wide, inst, policy,
                     MAX_ROUTES).gain.max()
        return gain / jnp.maximum(jnp.abs(solution_cost(routes, inst, policy)), 1.0)

    stopped = np.asarray(out.moves) < 40
    assert stopped.sum() >= 4
    for routes in np.asarray(out.routes)[stopped]:
        assert float(best_gain(jnp.asarray(routes))) <= EPSILON


def test_many_moves_per_iteration_stay_exact_and_within_a_traced_cap(scenarios):
    """With up to 8 moves on different routes per iteration and the move cap traced (the
    engine caps the search after an ejection apart): a cap of 3 applies at most 3 moves, a
    cap of 40 more than 3 from random tours (so 3 binds), and every result costs what the
    oracle says and covers every point once within max_routes routes."""
    scenario = scenarios["factory20-open"]
    (distances, params), inst, near, tours = _problem(scenario, 5, 8)

    @jax.jit
    def search(tours, cap):
        return local_search(_split(tours, inst), inst, near, "wait", MAX_ROUTES, cap,
                            screen=4, rounds=8)

    for cap in (3, 40):
        out = jax.tree.map(np.asarray, search(tours, jnp.int32(cap)))
        assert (out.moves <= 3).all() if cap == 3 else (out.moves > 3).all()
        for routes, cost in zip(out.routes, out.cost):
            assert sorted(x for x in routes.ravel() if x) == list(range(1, 21))
            assert len(rows_of(routes)) <= MAX_ROUTES
            reference = oracle(distances, params, rows_of(routes), "wait", scenario.node_ids)
            assert cost == pytest.approx(reference, rel=3e-5, abs=1e-3)


def test_the_lanes_change_nothing_but_the_order_of_work(scenarios):
    """Searched three at a time (lanes that take the next solution as theirs stop, several
    at once) or all at once, with a move cap, a fleet cap and whether to search given per
    solution, every solution comes out bit for bit the same; one not to search (inactive, or
    a cap of 0 moves) keeps its routes, their cost and no move, and the caps hold."""
    _, inst, near, tours = _problem(scenarios["factory20-open"], 7, 7)
    routes = jax.jit(_split)(tours, inst)
    caps = jnp.array([40, 3, 0, 40, 40, 7, 40], jnp.int32)
    fleets = jnp.array([4, 4, 4, 3, 4, 4, 4], jnp.int32)
    active = jnp.array([True, True, True, True, False, True, True])

    @functools.partial(jax.jit, static_argnums=(0,))
    def search(lanes):
        return local_search(routes, inst, near, "wait", fleets, caps, screen=4, wide=8,
                            active=active, rounds=2, lanes=lanes)

    out = jax.tree.map(np.asarray, search(3))
    chex.assert_trees_all_equal(search(None), out)
    still = ~np.asarray(active) | (np.asarray(caps) == 0)
    np.testing.assert_array_equal(out.routes[still], np.asarray(routes)[still])
    assert (out.moves[still] == 0).all() and (out.moves[~still] > 0).all()
    assert out.moves[1] <= 3 and out.moves[5] <= 7
    for i in np.flatnonzero(still):
        np.testing.assert_allclose(out.cost[i], total_cost(route_costs(routes[i], inst, "wait"),
                                                           routes[i], inst))
