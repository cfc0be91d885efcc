"""Each move's priced gain against the oracle's cost difference of the applied move."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxga.ga.instance import make_instance
from jaxga.params import POLICIES
from jaxga.search import moves as mv
from jaxga.search.neighbours import correlation, neighbours
from jaxga.search.timing import route_costs
from tests.search.conftest import oracle, problems, rows_of
from tests.search.test_timing import _random_solution

ROWS, SLOTS, MAX_ROUTES = 6, 10, 5
MOVES = {
    **{f"relocate{s}{'-before' if b else ''}": functools.partial(mv.relocate, span=s, before=b)
       for s in (1, 2, 3) for b in (False, True)},
    **{f"swap{a}{b}": functools.partial(mv.swap, span_u=a, span_v=b)
       for a, b in ((1, 1), (2, 1), (1, 2), (2, 2))},
    "two_opt": mv.two_opt,
    "two_opt_star": functools.partial(mv.two_opt_star, before=False),
    "two_opt_star-before": functools.partial(mv.two_opt_star, before=True),
    "two_opt_star_swap": mv.two_opt_star_swap,
}


@functools.cache
def _priced(policy):
    """Every move type at the same (u, v) pairs, priced: a dict by name, one compilation."""
    def one(routes, u, v, inst):
        ctx = mv.context(routes, inst.n)
        costs = route_costs(routes, inst, policy)
        return {name: mv.price(routes, costs, jax.vmap(lambda a, b: move(a, b, ctx))(u, v),
                               inst, policy, MAX_ROUTES) for name, move in MOVES.items()}

    return jax.jit(one)


def _apply(routes, priced, m):
    out = np.array(routes)
    ra, rb = priced.rows[m]
    out[ra], out[rb] = priced.routes[m, 0], priced.routes[m, 1]
    return out


def _check(priced, routes, before, problem, policy, ids, checked, name):
    """Apply each valid move of ``priced`` and compare its gain with the oracle's."""
    distances, params = problem
    for m in np.flatnonzero(np.isfinite(priced.gain)):
        moved = _apply(routes, priced, m)
        assert sorted(x for x in moved.ravel() if x) == list(range(1, 21))
        assert len(rows_of(moved)) <= MAX_ROUTES
        after = oracle(distances, params, rows_of(moved), policy, ids)
        assert priced.gain[m] == pytest.approx(
            before - after, abs=3e-5 * max(abs(before), abs(after)) + 1e-3), (name, m)
        checked[name] += 1


@pytest.mark.parametrize("policy", POLICIES)
def test_move_gain_equals_oracle_difference(scenarios, policy):
    """On random solutions, every valid move of each type is priced at the oracle's cost
    before minus after it, and the moved solution is a partition of the points within L slots
    and the fleet bound."""
    rng = np.random.default_rng(POLICIES.index(policy))
    checked = dict.fromkeys(MOVES, 0)
    for key, (distances, params) in zip(["factory20-open", "factory20"] * 2,
                                        problems(scenarios["factory20"], rng, 2)
                                        + problems(scenarios["factory20-open"], rng, 2)):
        ids = scenarios[key].node_ids
        inst = make_instance(distances, params)
        for _ in range(3):
            routes = _random_solution(rng, 20, MAX_ROUTES, SLOTS)
            routes = np.concatenate([routes, np.zeros((ROWS - MAX_ROUTES, SLOTS), np.int32)])
            u = rng.integers(1, 21, 40)
            v = np.where(rng.uniform(size=40) < 0.15, 0, rng.integers(1, 21, 40))
            by_move = jax.tree.map(np.asarray, _priced(policy)(
                jnp.asarray(routes), jnp.asarray(u, jnp.int32), jnp.asarray(v, jnp.int32), inst))
            before = oracle(distances, params, rows_of(routes), policy, ids)
            for name, priced in by_move.items():
                _check(priced, routes, before, (distances, params), policy, ids, checked, name)
    assert min(checked.values()) >= 10, checked


def test_neighbours_are_the_most_correlated(open20):
    """Each point's neighbours are distinct other points, in order of correlation, and no
    other point is more correlated than the last of them."""
    import jaxga
    from jaxga.params import params_from_scenario

    inst = make_instance(jaxga.flight_map(open20).distances, params_from_scenario(open20))
    near = np.asarray(neighbours(inst, 6)) - 1
    corr = np.asarray(correlation(inst))
    for u, row in enumerate(near):
        assert u not in row and len(set(row)) == 6
        assert (np.diff(corr[u, row]) >= 0).all()
        others = np.setdiff1d(np.arange(20), np.append(row, u))
        assert corr[u, others].min() >= corr[u, row[-1]]
