"""GA operators: OX, swap mutation, tournament selection, adaptive rates, NNC."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxga.distances import flight_map
from jaxga.ga.adaptive import adaptive_rate
from jaxga.ga.crossover import order_crossover
from jaxga.ga.decode import decode
from jaxga.ga.instance import make_instance
from jaxga.ga.mutation import swap_mutation
from jaxga.ga.nnc import nnc_tour
from jaxga.ga.selection import tournament
from jaxga.params import params_from_scenario, variant_ga_params


def _reference_ox(p1, p2, a, b):
    """Davis' OX written plainly: segment of p1 kept, the rest in p2's order after b, wrapping."""
    n = len(p1)
    child = [None] * n
    child[a:b + 1] = p1[a:b + 1]
    donors = [p2[(b + 1 + k) % n] for k in range(n) if p2[(b + 1 + k) % n] not in p1[a:b + 1]]
    slots = [(b + 1 + k) % n for k in range(n) if not a <= (b + 1 + k) % n <= b]
    for slot, gene in zip(slots, donors):
        child[slot] = gene
    return child


@pytest.mark.parametrize("n", [1, 2, 5, 20])
def test_order_crossover_matches_plain_ox(n):
    """Over 1000 random parent pairs, OX children are permutations equal to a plain OX with
    some segment [a, b] of parent 1 kept in place."""
    keys = jax.random.split(jax.random.key(1), 1000)
    rng = np.random.default_rng(0)
    p1 = np.stack([rng.permutation(n) for _ in range(1000)])
    p2 = np.stack([rng.permutation(n) for _ in range(1000)])
    children = np.asarray(jax.jit(jax.vmap(order_crossover))(keys, jnp.asarray(p1), jnp.asarray(p2)))
    for c, x, y in zip(children, p1, p2):
        assert sorted(c) == list(range(n))
        assert any(_reference_ox(list(x), list(y), a, b) == list(c)
                   for a in range(n) for b in range(a, n)), (x, y, c)
    if n == 20:  # parent 2 contributes: few children copy parent 1 whole
        kept = (children == p1).sum(axis=1)
        assert kept.min() < n // 2 and (kept == n).mean() < 0.2


def test_swap_mutation_swaps_two_positions():
    """A swap keeps a permutation and changes exactly two positions."""
    tour = jnp.arange(12)
    out = np.asarray(jax.vmap(swap_mutation, in_axes=(0, None))(
        jax.random.split(jax.random.key(0), 500), tour))
    for child in out:
        assert sorted(child) == list(range(12))
        assert (child != np.arange(12)).sum() == 2


def test_tournament_picks_the_cheapest_entrant():
    """Each selected index is the cheapest of its entrants; size 1 is uniform sampling."""
    cost = jnp.asarray(np.random.default_rng(2).permutation(50).astype(np.float32))
    key = jax.random.key(3)
    chosen = np.asarray(tournament(key, cost, 400, 3))
    entrants = np.asarray(jax.random.randint(key, (400, 3), 0, 50))
    np.testing.assert_array_equal(chosen, entrants[np.arange(400), np.argmin(np.asarray(cost)[entrants], 1)])
    big = np.asarray(tournament(key, cost, 400, 40))
    assert np.mean(np.asarray(cost)[big]) < np.mean(np.asarray(cost)[chosen]) < 24.5


def test_adaptive_rates_follow_formula_15():
    """Above the mean the rate falls linearly from pc1 to pc2 at the best; below it is pc1;
    a converged population (f_max = f_avg) gets pc1."""
    f = jnp.array([-10.0, -5.0, -2.0, 0.0])
    rate = np.asarray(adaptive_rate(f, jnp.float32(0.0), jnp.float32(-4.0), 0.9, 0.6))
    np.testing.assert_allclose(rate, [0.9, 0.9, 0.9 - 0.3 * 0.5, 0.6], rtol=1e-6)
    same = np.asarray(adaptive_rate(jnp.array([-3.0, -3.0]), jnp.float32(-3.0), jnp.float32(-3.0),
                                    0.5, 0.1))
    np.testing.assert_allclose(same, [0.5, 0.5])


@pytest.fixture(scope="module")
def open_instance(open20):
    return make_instance(flight_map(open20).distances, params_from_scenario(open20))


def test_nnc_tours_are_permutations_and_diverse(open_instance):
    """NNC gives permutations; the plain rule is the same for every key; randomised ones differ."""
    ga = jax.tree.map(jnp.asarray, variant_ga_params("hybrid"))
    keys = jax.random.split(jax.random.key(0), 32)
    plain = np.asarray(jax.vmap(lambda k: nnc_tour(k, open_instance, ga, "wait", False))(keys))
    varied = np.asarray(jax.vmap(lambda k: nnc_tour(k, open_instance, ga, "wait", True))(keys))
    for tour in np.concatenate([plain, varied]):
        assert sorted(tour) == list(range(20))
    assert (plain == plain[0]).all()
    assert len({tuple(t) for t in varied}) > 20


def test_nnc_beats_random_tours(open_instance):
    """The plain NNC tour decodes cheaper than the best of 300 random tours."""
    ga = jax.tree.map(jnp.asarray, variant_ga_params("hybrid"))

    @jax.jit  # one program, not some 130 compiled op by op
    def costs(inst):
        tour = nnc_tour(jax.random.key(0), inst, ga, "wait", False)
        random = jax.vmap(lambda k: jax.random.permutation(k, 20))(
            jax.random.split(jax.random.key(1), 300))
        return jax.vmap(lambda t: decode(t, inst, split="optimal", policy="wait",
                                         max_routes=5).cost)(jnp.concatenate([tour[None], random]))

    nnc, *random = np.asarray(costs(open_instance))
    assert nnc < min(random)
