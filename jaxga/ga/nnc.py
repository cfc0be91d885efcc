"""NNC initial solutions (paper section 3.6; it writes both NNC and NCC).

From the last point (the depot at first) the UAV goes to the unvisited point ``j`` that
minimises ``c_ij = d1 t_ij + d2 (s_j - tau) + d3 (e_j - (tau + t_ij))`` among the points that
keep its route feasible, ``tau`` being the UAV's current time (the end of its last inspection;
0 at the depot). When none does, a new UAV starts from the depot. The routes, concatenated,
form the giant tour (the chromosome).

Randomised constructions seed a diverse population: a random first point, and at each step
the runner-up candidate with probability ``nnc_noise``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ..params import GAParams
from .instance import Instance
from .loops import varying
from .routes import empty_route, extend, is_feasible, stops_from


def nnc_tour(key: jax.Array, inst: Instance, ga: GAParams, policy: str, randomised) -> jax.Array:
    """One NNC giant tour, a permutation of 0..n-1, shape (n,).

    Args:
        key: PRNG key.
        inst: the run's instance.
        ga: GA parameters (``nnc_weights``, ``nnc_noise``).
        policy: timing policy.
        randomised: bool (); False gives the plain rule from the depot.
    """
    n = inst.n
    nodes = jnp.arange(1, n + 1)
    k_first, k_steps = jax.random.split(key)
    first = jax.random.randint(k_first, (), 0, n)
    d1, d2, d3 = ga.nnc_weights[0], ga.nnc_weights[1], ga.nnc_weights[2]
    grow = jax.vmap(lambda r, stop: extend(r, stop, inst), in_axes=(None, 0))
    feasible = jax.vmap(lambda r: is_feasible(r, None, None, inst, policy))

    def step(carry, inputs):
        route, last, visited = carry
        index, k = inputs
        fresh = empty_route()
        stops = stops_from(last, nodes, inst)
        ok_here = feasible(grow(route, stops)) & ~visited
        ok_fresh = feasible(grow(fresh, stops)) & ~visited
        carry_on = ok_here.any()
        base = jax.tree.map(lambda a, b: jnp.where(carry_on, a, b), route, fresh)
        last = jnp.where(carry_on, last, 0)
        allowed = jnp.where(carry_on, ok_here, jnp.where(ok_fresh.any(), ok_fresh, ~visited))
        tau = base.clock
        leg = inst.travel[last, nodes]
        score = (d1 * leg + d2 * (inst.window_start[nodes] - tau)
                 + d3 * (inst.window_end[nodes] - (tau + leg)))
        score = jnp.where(allowed, score, jnp.inf)
        best = jnp.argmin(score)
        runner_up = jnp.argmin(score.at[best].set(jnp.inf))
        take_runner_up = (randomised & (jax.random.uniform(k) < ga.nnc_noise)
                          & jnp.isfinite(score[runner_up]))
        choice = jnp.where(take_runner_up, runner_up, best)
        choice = jnp.where(randomised & (index == 0), first, choice)
        route = extend(base, stops_from(last, nodes[choice], inst), inst)
        return (route, nodes[choice], visited.at[choice].set(True)), choice

    keys = jax.random.split(k_steps, n)
    init = (empty_route(), jnp.zeros((), jnp.int32), jnp.zeros(n, bool))
    _, tour = jax.lax.scan(step, varying(init, first), (jnp.arange(n), keys))
    return tour.astype(jnp.int32)
