"""One run's problem data as JAX arrays, indexed by node (0 is the depot)."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..params import Params
from ..penalty import horizon, violation_weight


class Instance(NamedTuple):
    """Everything the decoder reads, precomputed once per run.

    Per-node arrays have shape (n + 1,) with a dummy depot entry at 0.
    """

    distances: jax.Array      # (n+1, n+1) metres
    travel: jax.Array         # (n+1, n+1) seconds of flight
    window_start: jax.Array   # (n+1,) s_i
    window_end: jax.Array     # (n+1,) e_i
    tolerance_start: jax.Array  # (n+1,) S_i
    tolerance_end: jax.Array  # (n+1,) E_i
    service: jax.Array        # (n+1,) A_i, seconds
    load: jax.Array           # (n+1,) each visit's load, units of params.capacity
    params: Params            # the run's scalars (and per-point fields, by point)
    weight: jax.Array         # () yuan per violation, see jaxga.penalty
    horizon: jax.Array        # () seconds, see jaxga.penalty
    # () int32 fewest UAVs any feasible plan needs (jaxga.diagnose.fleet_lower_bound), where
    # the batch computed it; the memetic education skips ejections that cannot pay below it.
    fleet_floor: jax.Array | None = None
    # () bool: under ``wait``, a start past its tolerance window counts from the window's end
    # for the points after it (time warp, jaxga.search.penalty); None: never.
    warp: jax.Array | None = None

    @property
    def n(self) -> int:
        """Number of points."""
        return self.service.shape[0] - 1


def make_instance(distances: jax.Array, params: Params) -> Instance:
    """Build the :class:`Instance` of one run from its distances (metres) and parameters."""
    distances = jnp.asarray(distances, dtype=jnp.float32)
    params = jax.tree.map(lambda x: jnp.asarray(x, dtype=jnp.float32), params)
    by_node = lambda x: jnp.concatenate([jnp.zeros((1,), x.dtype), x])  # noqa: E731
    return Instance(
        distances=distances,
        travel=distances / params.speed,
        window_start=by_node(params.window_start),
        window_end=by_node(params.window_end),
        tolerance_start=by_node(params.tolerance_start),
        tolerance_end=by_node(params.tolerance_end),
        service=by_node(params.service),
        load=by_node(params.load),
        params=params,
        weight=violation_weight(jnp, distances, params),
        horizon=horizon(jnp, params),
    )
