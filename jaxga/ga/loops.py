"""Loop carries that are batched from the start, so that ``vmap`` traces a loop's body once.

Under ``vmap``, JAX batches a ``scan`` or ``while_loop`` by a fixpoint: it traces the body with
the initial carry's batched parts, and again each time it finds that a part becomes batched
inside (a counter that starts as a constant, say). Every extra pass re-traces the whole body,
with the loops nested in it, at every level of ``vmap`` above; in the memetic program
(vmapped over runs and children, with route timings vmapped over moves inside a
``while_loop``) those passes were a large share of the tracing time. A carry that depends on
the batched inputs from the start is batched at the first pass.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def varying(carry, anchor: jax.Array):
    """``carry`` (a pytree) unchanged in value, each leaf made to depend on the scalar
    ``anchor`` (any traced value of the same run), so that under ``vmap`` it is batched
    wherever ``anchor`` is. XLA's simplifier folds a select of two equal operands away, so
    it costs nothing at run time."""
    anchor = jnp.asarray(anchor).ravel()[0]
    same = anchor == anchor  # NaN makes it False; both branches are the leaf anyway
    return jax.tree.map(lambda leaf: jnp.where(same, leaf, leaf), carry)
