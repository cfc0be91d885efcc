"""Survivor selection of the memetic search: HGS's biased fitness (Vidal et al. 2012,
section 3.4), for one population or for a feasible and an infeasible subpopulation, and the
restart's rule.

The biased fitness of an individual is the rank of its cost plus, weighted by the share of
non-elite survivors, the rank of its diversity (its summed broken-pairs distance to its
:data:`CLOSEST` closest others), so that clones and near-clones of good solutions give way
to different ones; the best always survives.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

# HGS's defaults: individuals whose diversity counts (nClosest) and elites (nbElite).
CLOSEST = 3
ELITES = 4


def successors(routes: jax.Array, n: int) -> jax.Array:
    """(n + 1,) int32 each node's successor in a solution (R, L) (0: the depot); entry 0 is
    unused."""
    following = jnp.concatenate([routes[:, 1:], jnp.zeros_like(routes[:, :1])], axis=1)
    target = jnp.where(routes > 0, routes, n + 1).ravel()
    return jnp.zeros(n + 1, jnp.int32).at[target].set(following.ravel(), mode="drop")


def broken_pairs(succ: jax.Array) -> jax.Array:
    """(M, M) int32 broken-pairs distance of M solutions given by their successors
    (M, n + 1): the number of points whose successor differs (a count, so that sums of
    distances are exact in any order)."""
    return (succ[:, None, 1:] != succ[None, :, 1:]).sum(axis=-1, dtype=jnp.int32)


def rank(x: jax.Array) -> jax.Array:
    """(M,) int32 each entry's place in ascending order (ties: by index)."""
    return jnp.argsort(jnp.argsort(x, stable=True), stable=True)


def biased_fitness(cost: jax.Array, distance: jax.Array, size: int,
                   member: jax.Array | bool = True) -> jax.Array:
    """(M,) HGS's biased fitness of M individuals (lower is better): the rank of the cost plus,
    weighted by the share of non-elites among ``size`` survivors, the rank of the diversity
    (the summed distance to the :data:`CLOSEST` closest others in ``distance`` (M, M));
    the best is -1. Ranks are among the ``member`` (M,) bool individuals, which come first
    where the others' costs are infinite (as both callers make them)."""
    m = cost.shape[0]
    closest = -jax.lax.top_k(-distance, min(CLOSEST, m - 1))[0]
    diversity = closest.sum(axis=1)  # the mean's order, exactly
    biased = rank(cost) + (1.0 - min(ELITES, size) / size) * rank(
        jnp.where(member, -diversity, jnp.inf))
    return jnp.where(jnp.arange(m) == jnp.argmin(cost), -1.0, biased)


def survivors(cost: jax.Array, succ: jax.Array, size: int) -> jax.Array:
    """Indices (size,) of the ``size`` individuals of least biased fitness among M, the best
    one first. Individuals of infinite ``cost`` are absent: they count in no one's
    diversity and come after every present one.

    Args:
        cost: (M,) penalised costs.
        succ: (M, n + 1) int32 successors of each solution (:func:`successors`).
        size: survivors (static).
    """
    m, n = cost.shape[0], succ.shape[1] - 1
    present = jnp.isfinite(cost)
    apart = ~(present[:, None] & present[None, :]) | jnp.eye(m, dtype=bool)  # or one's own
    distance = jnp.where(apart, n + 1, broken_pairs(succ))
    return jnp.argsort(biased_fitness(cost, distance, size, present), stable=True)[:size]


def grouped_survivors(cost: jax.Array, relaxed_cost: jax.Array, ok: jax.Array,
                      succ: jax.Array, sizes: tuple[int, int]) -> jax.Array:
    """Indices (sum(sizes),) of the survivors of two subpopulations among M individuals
    (HGS's): the ``sizes[0]`` feasible ones of least biased fitness by ``cost``, then the
    ``sizes[1]`` infeasible ones by ``relaxed_cost``, each ranked and diversified among its
    own kind; a kind with too few fills with the other's next best. The least ``cost``
    always survives, first (where no plan is feasible, the infeasible one of least full
    cost). Individuals of infinite ``cost`` are absent.

    Args:
        cost, relaxed_cost: (M,) the costs under the full and the relaxed penalty.
        ok: (M,) bool whether each is feasible.
        succ: (M, n + 1) int32 successors of each solution (:func:`successors`).
        sizes: feasible and infeasible survivors (static).
    """
    m, n = cost.shape[0], succ.shape[1] - 1
    present = jnp.isfinite(cost)
    kind = jnp.where(present, ok, 2)  # the absent are no one's closest
    apart = (kind[:, None] != kind[None, :]) | jnp.eye(m, dtype=bool)
    distance = jnp.where(apart, n + 1, broken_pairs(succ))

    def order(member, by, size):
        biased = biased_fitness(jnp.where(member, by, jnp.inf), distance, size, member)
        return rank(jnp.where(member, biased, jnp.inf)), member.sum()

    order_f, count_f = order(present & ok, cost, sizes[0])
    order_i, count_i = order(present & ~ok, relaxed_cost, sizes[1])
    quota_f = sizes[0] + jnp.maximum(sizes[1] - count_i, 0)
    quota_i = sizes[1] + jnp.maximum(sizes[0] - count_f, 0)
    best = jnp.arange(m) == jnp.argmin(cost)
    chosen = present & (jnp.where(ok, order_f < quota_f, order_i < quota_i) | best)
    place = jnp.where(best, -1, jnp.where(ok, order_f, m + order_i))
    return jnp.argsort(jnp.where(chosen, place, 2 * m + jnp.arange(m)), stable=True)[
        :sizes[0] + sizes[1]]


def candidate_cost(population_cost: jax.Array, children_cost: jax.Array,
                   restart: jax.Array) -> jax.Array:
    """(N + C,) the costs survivor selection ranks the population (N,) and its children (C,)
    by: their own, except on a restart, when every member of the population but its best
    ranks last (infinite), so that it survives only if the children are too few."""
    merged = jnp.concatenate([population_cost, children_cost])
    index = jnp.arange(merged.shape[0])
    dropped = restart & (index < population_cost.shape[0]) & (index != jnp.argmin(population_cost))
    return jnp.where(dropped, jnp.inf, merged)
