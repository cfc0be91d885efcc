"""Davis' order crossover, OX (docs/algorithm.md).

A random segment of parent 1 stays in place; the other positions are filled, starting right
after the segment and wrapping around, with parent 2's genes in parent 2's order starting
right after the segment, skipping the genes already in the segment.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def order_crossover(key: jax.Array, parent1: jax.Array, parent2: jax.Array) -> jax.Array:
    """One OX child of two permutations of 0..n-1, shape (n,): parent 1's segment in place."""
    n = parent1.shape[0]
    cut = jax.random.randint(key, (2,), 0, n)
    a, b = cut.min(), cut.max()
    positions = jnp.arange(n)
    in_segment = (positions >= a) & (positions <= b)
    kept = jnp.zeros(n, bool).at[parent1].set(in_segment)  # kept[gene]: gene is in the segment
    after = (positions + b + 1) % n                          # positions from b + 1, wrapping
    donors = parent2[after]
    # Parent 2's unused genes in order, and the free positions in order, ranked by running
    # counts (linear time; a stable sort of the flags would do the same in n log n).
    unused = ~kept[donors]
    genes = jnp.zeros_like(parent1).at[jnp.where(unused, jnp.cumsum(unused) - 1, n)].set(
        donors, mode="drop")
    free = ~in_segment[after]
    filled = jnp.where(free, genes[jnp.cumsum(free) - 1], parent1[after])
    return jnp.zeros_like(parent1).at[after].set(filled)
