"""Route ejection: empty a solution's smallest route and insert its points into the other
routes where they cost least, so that the education can reach plans with a UAV fewer.

The local search empties a route one move at a time, and each move must lower the cost: a
route of five or more points whose points cost more elsewhere than where they are is never
emptied, however much its fixed cost would save (a plan with a UAV fewer often sits behind
several moves that each raise the cost). Ejection takes that whole step at once: the
smallest non-empty route's points leave it, and each in turn (in route order) goes to the
position of least exact added cost in the other routes, even where that breaks a window or
a battery (only a point no other route has room for goes back). The education then searches
again from the result with no more routes than it has, so that the search repairs the
breaks inside the smaller fleet, and keeps the better of the two local optima
(:func:`jaxga.search.engine.educate`).

Each insertion prices positions exactly, by re-timing the route with the point inserted:
every position of every route when there are at most :data:`PRICED` of them (R L route
timings of L slots per point), else the :data:`PRICED` positions of least detour (the metres
the point adds between its two neighbours), so that the work per point stays bounded as R
and L grow; the points inserted are only the ejected route's.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ..ga.instance import Instance, at_row
from .routes import lengths
from .timing import route_cost, route_costs

# Insertion positions priced exactly per ejected point (factory20's 6 x 20 are all of them).
PRICED = 128


def inserted(row: jax.Array, position: jax.Array, node: jax.Array) -> jax.Array:
    """Route ``row`` (L,) with ``node`` placed at slot ``position`` and the nodes from there on
    moved one slot later (the row must have an empty slot)."""
    slots = jnp.arange(row.shape[0])
    later = jnp.concatenate([jnp.zeros(1, row.dtype), row[:-1]])
    return jnp.where(slots < position, row, jnp.where(slots == position, node, later))


def cheapest_insertion(routes: jax.Array, costs: jax.Array, node: jax.Array,
                       open_rows: jax.Array, last_resort: jax.Array, inst: Instance,
                       policy: str) -> tuple[jax.Array, jax.Array]:
    """``node`` inserted into the solution (R, L) at the position of least added cost among
    the rows ``open_rows`` (R,) bool that have an empty slot, the rows ``last_resort`` (R,)
    bool only if no other has (ties: the first row, then slot); ``costs`` (R,) are the routes'
    costs, returned updated. Some open row must have room. With more than :data:`PRICED`
    positions, the least added cost among the :data:`PRICED` of least detour."""
    rows, slots = routes.shape
    size = lengths(routes)
    row_index, slot_index = jnp.meshgrid(jnp.arange(rows), jnp.arange(slots), indexing="ij")
    allowed = open_rows[:, None] & (slot_index <= size[:, None]) & (size[:, None] < slots)
    preferred = allowed & ~last_resort[:, None]
    chosen = jnp.where(preferred.any(), preferred, allowed).ravel()
    q, j = row_index.ravel(), slot_index.ravel()
    if rows * slots > PRICED:
        home = 0 if inst.vehicles is None else inst.vehicles.depot[:, None]  # each row's centre
        origin = 0 if inst.vehicles is None else inst.vehicles.origin[:, None]
        before = jnp.where(slot_index > 0, jnp.roll(routes, 1, axis=1), origin)
        after = jnp.where(routes > 0, routes, home)
        d = inst.distances
        detour = (d[before, node] + d[node, after] - d[before, after]).ravel()
        picked = jax.lax.top_k(jnp.where(chosen, -detour, -jnp.inf), PRICED)[1]
        q, j, chosen = q[picked], j[picked], chosen[picked]
    priced = jax.vmap(lambda a, b: route_cost(inserted(routes[a], b, node), at_row(inst, a),
                                              policy))(q, j)
    best = jnp.argmin(jnp.where(chosen, priced - costs[q], jnp.inf))
    row, slot = q[best], j[best]
    return routes.at[row].set(inserted(routes[row], slot, node)), costs.at[row].set(priced[best])


def eject_smallest(routes: jax.Array, inst: Instance, policy: str) -> jax.Array:
    """The solution (R, L) after emptying its smallest route and inserting its points, in
    route order, each by :func:`cheapest_insertion` into the other routes (the emptied one
    as the last resort).

    Args:
        routes: (R, L) int32 a solution with at least one non-empty route.
        inst: the run's instance.
        policy: timing policy (static).
    """
    rows, slots = routes.shape
    size = lengths(routes)
    smallest = jnp.argmin(jnp.where(size > 0, size, slots + 1))
    ejected = routes[smallest]
    routes = routes.at[smallest].set(0)
    emptied = jnp.arange(rows) == smallest
    open_rows = (size > 0) | emptied  # never a spare row

    def insert(k, carry):
        return cheapest_insertion(*carry, ejected[k], open_rows, emptied, inst, policy)

    # A loop over the ejected points only (under vmap, as many as the batch's largest).
    routes, _ = jax.lax.fori_loop(0, size[smallest], insert,
                                  (routes, route_costs(routes, inst, policy)))
    return routes
