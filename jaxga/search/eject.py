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


def insertion_positions(routes: jax.Array, node: jax.Array, allowed: jax.Array, inst: Instance,
                        count: int | None = None) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Where ``node`` may go in a solution (R, L): (rows, slots, allowed) (P,) of every
    position, or with more than ``count`` (static; None: :data:`PRICED`) positions the
    ``count`` of least detour (the metres ``node`` adds between its two neighbours) among
    the ``allowed`` (R, L) bool ones, a slot j placing it before the route's point j."""
    count = PRICED if count is None else count
    rows, slots = routes.shape
    row_index, slot_index = jnp.meshgrid(jnp.arange(rows), jnp.arange(slots), indexing="ij")
    q, j, allowed = row_index.ravel(), slot_index.ravel(), allowed.ravel()
    if rows * slots > count:
        home = 0 if inst.vehicles is None else inst.vehicles.depot[:, None]  # each row's centre
        origin = 0 if inst.vehicles is None else inst.vehicles.origin[:, None]
        before = jnp.where(slot_index > 0, jnp.roll(routes, 1, axis=1), origin)
        after = jnp.where(routes > 0, routes, home)
        d = inst.distances
        detour = (d[before, node] + d[node, after] - d[before, after]).ravel()
        picked = jax.lax.top_k(jnp.where(allowed, -detour, -jnp.inf), count)[1]
        q, j, allowed = q[picked], j[picked], allowed[picked]
    return q, j, allowed


def cheapest_insertion(routes: jax.Array, costs: jax.Array, node: jax.Array,
                       open_rows: jax.Array, last_resort: jax.Array, inst: Instance,
                       policy: str) -> tuple[jax.Array, jax.Array]:
    """``node`` inserted into the solution (R, L) at the position of least added cost among
    the rows ``open_rows`` (R,) bool that have an empty slot, the rows ``last_resort`` (R,)
    bool only if no other has (ties: the first row, then slot); ``costs`` (R,) are the routes'
    costs, returned updated. Some open row must have room. With more than :data:`PRICED`
    positions, the least added cost among the :data:`PRICED` of least detour."""
    slots = routes.shape[1]
    size = lengths(routes)
    slot_index = jnp.arange(slots)[None, :]
    allowed = open_rows[:, None] & (slot_index <= size[:, None]) & (size[:, None] < slots)
    preferred = allowed & ~last_resort[:, None]
    q, j, chosen = insertion_positions(routes, node, jnp.where(preferred.any(), preferred,
                                                                allowed), inst)
    priced = jax.vmap(lambda a, b: route_cost(inserted(routes[a], b, node), at_row(inst, a),
                                              policy))(q, j)
    best = jnp.argmin(jnp.where(chosen, priced - costs[q], jnp.inf))
    row, slot = q[best], j[best]
    return routes.at[row].set(inserted(routes[row], slot, node)), costs.at[row].set(priced[best])


def inserted_all(routes: jax.Array, nodes: jax.Array, count: jax.Array, open_rows: jax.Array,
                 last_resort: jax.Array, inst: Instance, policy: str) -> jax.Array:
    """The solution (R, L) with ``nodes[:count]`` inserted in turn, each by
    :func:`cheapest_insertion` (a loop over ``count`` points only: under vmap, as many as
    the batch's largest)."""
    def insert(k, carry):
        return cheapest_insertion(*carry, nodes[k], open_rows, last_resort, inst, policy)

    routes, _ = jax.lax.fori_loop(0, count, insert, (routes, route_costs(routes, inst, policy)))
    return routes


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
    return inserted_all(routes, ejected, size[smallest], (size > 0) | emptied, emptied, inst,
                        policy)  # never into a spare row
