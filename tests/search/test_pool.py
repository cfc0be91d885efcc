"""Route removal by the ejection pool against the oracle."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxga.search.pool import remove_route, removed
from jaxga.search.routes import lengths
from tests.search.conftest import oracle, rows_of
from tests.search.test_eject import SLOTS, _solutions


def test_removed_moves_the_rest_one_slot_back():
    row = jnp.array([3, 5, 7, 0], jnp.int32)
    for slot, expected in [(0, [5, 7, 0, 0]), (1, [3, 7, 0, 0]), (2, [3, 5, 0, 0])]:
        np.testing.assert_array_equal(removed(row, slot), expected)


@pytest.mark.parametrize("policy", ["wait", "flexible"])
def test_an_emptied_pool_leaves_a_feasible_cheaper_plan_of_a_route_fewer(scenarios, policy):
    """Every point stays served once and no spare row opens; where the pool of a feasible
    plan empties, the plan has a route fewer, still breaks nothing and costs less than
    before, by the oracle (the budget); where it does not, its last points are placed all
    the same."""
    rng = np.random.default_rng(11)
    remove = jax.jit(jax.vmap(lambda r, k, inst: remove_route(r, k, inst, policy, 60),
                              in_axes=(0, 0, None)))
    scenario = scenarios["factory20-open"]
    emptied = 0
    for distances, params, inst, routes in _solutions(scenario, policy, rng):
        keys = jax.random.split(jax.random.PRNGKey(int(rng.integers(1 << 30))), len(routes))
        out, left = jax.tree.map(np.asarray, remove(jnp.asarray(routes), keys, inst))
        for before, after, rest in zip(routes, out, left):
            assert sorted(x for x in after.ravel() if x) == list(range(1, 21))
            used_before = np.asarray(lengths(jnp.asarray(before))) > 0
            assert not ((np.asarray(lengths(jnp.asarray(after))) > 0) & ~used_before).any()
            assert (after > 0).sum(axis=1).max() <= SLOTS
            ids = scenario.node_ids
            cost_before = oracle(distances, params, rows_of(before), policy, ids)
            if rest == 0 and used_before.sum() > 1 and cost_before < float(inst.weight):
                cost_after = oracle(distances, params, rows_of(after), policy, ids)
                assert len(rows_of(after)) == len(rows_of(before)) - 1
                assert cost_after < float(inst.weight)  # feasible
                assert cost_after < cost_before
                emptied += 1
    assert emptied > 2
