"""Tournament selection with replacement (docs/algorithm.md)."""

from __future__ import annotations

import jax
import jax.numpy as jnp


def tournament(key: jax.Array, cost: jax.Array, count: int, size: int) -> jax.Array:
    """Indices of ``count`` parents, each the cheapest of ``size`` individuals drawn uniformly
    with replacement.

    Args:
        key: PRNG key.
        cost: (N,) penalised costs (lower is better).
        count: number of parents to draw (static).
        size: tournament size (static).

    Returns:
        (count,) int32 indices into the population.
    """
    entrants = jax.random.randint(key, (count, size), 0, cost.shape[0])
    return jnp.take_along_axis(entrants, jnp.argmin(cost[entrants], axis=1)[:, None], 1)[:, 0]
