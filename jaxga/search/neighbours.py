"""Granular neighbourhoods: each point's nearest points in space and time.

The moves of the local search only relate a point ``u`` to its ``k`` most correlated points
``v`` (Toth and Vigo's granular search, as HGS uses it; Vidal et al. 2012, and for time
windows Vidal et al. 2013). The correlation of going ``u -> v`` is the flight time plus the
waiting and the lateness that the agreed windows imply when ``u`` starts as its window
opens: ``t_uv + 0.2 max(s_v - (s_u + A_u + t_uv), 0) + 1.0 max(s_u + A_u + t_uv - e_v, 0)``,
HGS-TW's weights; the smaller of the two directions makes it symmetric (as PyVRP does).
It is computed from the run's :class:`~jaxga.ga.instance.Instance`, so a sweep over speed or
windows changes the neighbourhoods without recompiling.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ..ga.instance import Instance

# HGS-TW's weights of waiting and of lateness against flight time (Vidal et al. 2013).
WAIT_WEIGHT = 0.2
LATE_WEIGHT = 1.0


def correlation(inst: Instance) -> jax.Array:
    """(n, n) float32 seconds: the symmetric correlation of every pair of points, +inf on the
    diagonal."""
    travel = inst.travel[1:inst.n + 1, 1:inst.n + 1]  # the points (rows past them: centres)
    opens, closes = inst.window_start[1:], inst.window_end[1:]
    arrival = (opens + inst.service[1:])[:, None] + travel
    cost = (travel + WAIT_WEIGHT * jnp.maximum(opens[None, :] - arrival, 0.0)
            + LATE_WEIGHT * jnp.maximum(arrival - closes[None, :], 0.0))
    cost = jnp.minimum(cost, cost.T)
    return jnp.where(jnp.eye(inst.n, dtype=bool), jnp.inf, cost)


def neighbours(inst: Instance, k: int) -> jax.Array:
    """Each point's ``k`` most correlated points (nearest first; ties to the lower index).

    Args:
        inst: the run's instance.
        k: neighbours per point (static); at most n - 1 are taken.

    Returns:
        (n, min(k, n - 1)) int32 node indices 1..n; row u - 1 lists node u's neighbours.
    """
    k = max(1, min(k, inst.n - 1))
    # A stable sort: lax.top_k leaves the order of ties to the backend (see local_search).
    nearest = jnp.argsort(correlation(inst), axis=-1, stable=True)[:, :k]
    return (nearest + 1).astype(jnp.int32)
