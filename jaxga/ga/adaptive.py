"""Adaptive crossover and mutation rates, formula (15) of the paper (Srinivas and Patnaik).

With fitness ``f = -cost`` (penalties included) and ``f_max``, ``f_avg`` over the current
population::

    pc = pc1 - (pc1 - pc2) (f' - f_avg) / (f_max - f_avg)   if f' >= f_avg, else pc1
    pm = pm1 - (pm1 - pm2) (f  - f_avg) / (f_max - f_avg)   if f  >= f_avg, else pm1

``f'`` is the better of the two parents, ``f`` the parent a child came from. A converged
population (``f_max = f_avg``) uses pc1 and pm1.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def adaptive_rate(fitness: jax.Array, f_max: jax.Array, f_avg: jax.Array, high: jax.Array,
                  low: jax.Array) -> jax.Array:
    """Formula (15): ``high`` below the average, falling linearly to ``low`` at the best."""
    spread = f_max - f_avg
    scale = jnp.where(spread > 0, (fitness - f_avg) * (1.0 / jnp.where(spread > 0, spread, 1.0)),
                      0.0)
    return jnp.where((fitness >= f_avg) & (spread > 0), high - (high - low) * scale, high)
