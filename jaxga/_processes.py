"""Batches over several JAX processes: global inputs, gathered outputs, one clock.

After ``jax.distributed.initialize``, ``jax.devices()`` spans every process and each process
makes the same :func:`jaxga.solve` call. The run axis is laid over all the devices; every
process holds the whole batch's inputs and cuts the shards of its own devices from them
(``jax.make_array_from_callback``), and the results are gathered back to every process
(``process_allgather``), so each one returns the full :class:`~jaxga.result.Result`. With one
process these are plain ``jax.device_put`` and ``np.asarray``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax.experimental import multihost_utils


def put(tree, sharding: jax.sharding.Sharding):
    """``tree``'s arrays placed on ``sharding``; over several processes, global arrays of
    which each process supplies its own devices' shards (every process passes the same
    values). PRNG keys travel as their key data."""
    if jax.process_count() == 1:
        return jax.device_put(tree, sharding)
    return jax.tree.map(lambda x: _global(x, sharding), tree)


def _global(x, sharding: jax.sharding.Sharding) -> jax.Array:
    if jnp.issubdtype(x.dtype, jax.dtypes.prng_key):
        return jax.random.wrap_key_data(_global(jax.random.key_data(x), sharding),
                                        impl=jax.random.key_impl(x))
    host = np.asarray(x)
    return jax.make_array_from_callback(host.shape, sharding, lambda index: host[index])


def fetch(x: jax.Array) -> np.ndarray:
    """``x`` as a NumPy array, gathered from every process when it spans several."""
    if x.is_fully_addressable:
        return np.asarray(x)
    return multihost_utils.process_allgather(x, tiled=True)


def agreed_seconds(seconds: float) -> float:
    """Process 0's measurement of a duration (seconds), on every process: stops driven by
    the clock (``time_limit``) then fall after the same chunk everywhere, as the collective
    programs require."""
    if jax.process_count() == 1:
        return seconds
    return float(multihost_utils.broadcast_one_to_all(np.float32(seconds)))
