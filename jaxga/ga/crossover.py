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
    a, b = jnp.sort(jax.random.randint(key, (2,), 0, n))
    positions = jnp.arange(n)
    in_segment = (positions >= a) & (positions <= b)
    kept = jnp.zeros(n, bool).at[parent1].set(in_segment)  # kept[gene]: gene is in the segment
    after = (positions + b + 1) % n                          # positions from b + 1, wrapping
    donors = parent2[after]
    # Stable sorts put parent 2's unused genes, and the free positions, first, in order.
    genes = donors[jnp.argsort(kept[donors], stable=True)]
    slots = after[jnp.argsort(in_segment[after], stable=True)]
    fill = positions < n - (b - a + 1)
    return parent1.at[jnp.where(fill, slots, n)].set(genes, mode="drop")
