"""Swap mutation: exchange the genes at two distinct random positions (docs/algorithm.md)."""

from __future__ import annotations

import jax


def swap_mutation(key: jax.Array, tour: jax.Array) -> jax.Array:
    """``tour`` (n,) with two distinct random positions swapped (unchanged if n < 2)."""
    n = tour.shape[0]
    if n < 2:
        return tour
    k1, k2 = jax.random.split(key)
    i = jax.random.randint(k1, (), 0, n)
    j = (i + jax.random.randint(k2, (), 1, n)) % n
    return tour.at[i].set(tour[j]).at[j].set(tour[i])
