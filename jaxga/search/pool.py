"""Route removal by an ejection pool: a plan with a UAV fewer, searched for at a budget
(after Nagata and Bräysy 2009, "A powerful route minimization heuristic for the vehicle
routing problem with time windows"; simplified, docs/algorithm.md).

A random route of a solution is emptied and its points go to a pool, a stack. Step by step
the point on top goes back into the other routes:

- where some position keeps its route feasible and the plan cheaper than the solution (so
  that the UAV fewer pays), at the one of least added cost among those that keep the plan's
  window penalties at or under the solution's where there are such (so that the detours
  alone pay for the UAV fewer where they can, as under hard windows: a plan that bought it
  with lateness was one the search then could not repair), else among all;
- else in exchange for one point of the route it enters, or two consecutive points where
  no single one will do (the first within :data:`REACH` slots of where it enters), which
  go on the pool: among the exchanges that keep the route feasible and the plan cheaper
  (first those that keep its window penalties at or under the solution's, as above), one
  whose ejected points have failed least often to find a place (counted per point), then
  the one of least added cost;
- else it goes to the bottom of the pool.

Each time a point finds no simple place it counts one failure more, so that hard points
stay where they are put and easy ones make way for them. The route emptied is drawn with
weights 1 / size², small ones first. Where the pool is not empty after
``steps`` steps, its points are placed where they cost least, feasible or not, as
:func:`jaxga.search.eject.eject_smallest` places a route's points; the education's search
then repairs what they broke. Every price is the exact cost of the route re-timed, over the
:data:`~jaxga.search.eject.PRICED` positions of least detour for a placement and the
:data:`EXCHANGED` of least detour for an exchange (a full route is never entered after its
last point), so a step re-times a bounded number of routes, each in O(L) for routes of L
slots, whatever n.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..ga.instance import Instance, at_row
from ..ga.loops import varying
from .eject import insertion_positions, inserted, inserted_all
from .routes import lengths
from .timing import ordered_sum, route_cost_and_penalty, route_costs_and_penalties

# Positions of least detour at which an exchange of the pool's point for one or two of the
# route's points is priced, each with the points up to REACH slots before or after it,
# singly and in pairs: on routes of L slots, a step's exchanges re-time 64 (2 REACH + 1)
# routes, not 64 (L + 1) (on Solomon's R201, L = 72, a third of the time).
EXCHANGED = 32
REACH = 8


def removed(row: jax.Array, slot: jax.Array) -> jax.Array:
    """Route ``row`` (L,) without its point at ``slot``, the later ones one slot earlier."""
    slots = jnp.arange(row.shape[0])
    later = jnp.concatenate([row[1:], jnp.zeros(1, row.dtype)])
    return jnp.where(slots < slot, row, later)


class _Pool(NamedTuple):
    routes: jax.Array  # (R, L) int32 the solution without the pool's points
    costs: jax.Array   # (R,) float32 each route's penalised cost, yuan
    penalties: jax.Array  # (R,) float32 the window penalties in each route's cost, yuan
    nodes: jax.Array   # (n,) int32 the pool, a stack: its top at count - 1
    count: jax.Array   # () int32 points in the pool
    failed: jax.Array  # (n + 1,) int32 per node, the steps at which it found no simple place
    steps: jax.Array   # () int32 steps taken


class _Budget(NamedTuple):
    cost: jax.Array     # () float32 the plan's penalised cost stays under it, yuan
    penalty: jax.Array  # () float32 its window penalties preferably at or under it, yuan


def _within(pool: _Pool, row, priced, penalty, inst: Instance, budget: _Budget):
    """(whether route ``row`` re-priced at ``priced`` stays feasible and keeps the plan
    under the budget's cost, whether its window penalties ``penalty`` keep the plan's at or
    under the budget's), for arrays of one shape."""
    cost = ordered_sum(pool.costs) + (priced - pool.costs[row])
    penalties = ordered_sum(pool.penalties) + (penalty - pool.penalties[row])
    return (priced < inst.weight) & (cost < budget.cost), penalties <= budget.penalty


def _placements(pool: _Pool, node, closed, inst: Instance, policy: str, budget: _Budget):
    """(routes, costs, penalties, feasible) of the solution with ``node`` at its cheapest
    position that keeps its route feasible and the plan within ``budget`` (the module's)."""
    routes, costs = pool.routes, pool.costs
    size = lengths(routes)
    slot_index = jnp.arange(routes.shape[1])[None, :]
    allowed = (~closed & (size > 0))[:, None] & (slot_index <= size[:, None]) & (
        size[:, None] < routes.shape[1])
    q, j, chosen = insertion_positions(routes, node, allowed, inst)
    priced, penalty = jax.vmap(lambda a, b: route_cost_and_penalty(
        inserted(routes[a], b, node), at_row(inst, a), policy))(q, j)
    fits, calm = _within(pool, q, priced, penalty, inst, budget)
    ok = chosen & fits
    use = jnp.where((ok & calm).any(), ok & calm, ok)
    best = jnp.argmin(jnp.where(use, priced - costs[q], jnp.inf))
    row = q[best]
    return (routes.at[row].set(inserted(routes[row], j[best], node)),
            costs.at[row].set(priced[best]), pool.penalties.at[row].set(penalty[best]),
            ok.any())


def _exchanges(pool: _Pool, node, closed, inst: Instance, policy: str, budget: _Budget):
    """(routes, costs, penalties, ejected (2,) nodes (0: none), feasible) of the best
    exchange of ``node`` for one or two consecutive points of the route it enters (see the
    module)."""
    routes, costs = pool.routes, pool.costs
    rows, slots = routes.shape
    size = lengths(routes)
    allowed = (~closed & (size > 0))[:, None] & (jnp.arange(slots)[None, :] <= size[:, None])
    q, j, chosen = insertion_positions(routes, node, allowed, inst, EXCHANGED)
    # The route with the node in it, one slot longer, then each slot i within REACH of the
    # node's (and i + 1) out.
    grown = jax.vmap(lambda a, b: inserted(jnp.concatenate([routes[a], jnp.zeros(1, jnp.int32)]),
                                           b, node))(q, j)  # (P, L + 1)
    offsets = jnp.arange(-REACH, REACH + 1)
    pair = jnp.array([False, True])

    def exchange(row, slot, offset, two):
        at = jnp.clip(slot + offset, 0, slots)
        once = removed(row, at)
        rest = jnp.where(two, removed(once, at), once)[:slots]
        ejected = jnp.stack([row[at], jnp.where(two, row[jnp.minimum(at + 1, slots)], 0)])
        size = (row > 0).sum()
        valid = (slot + offset >= 0) & (at != slot) & (at < size) & ~(
            two & ((at + 1 == slot) | (at + 1 >= size)))
        return rest, ejected, valid

    # (P, 2, 2 REACH + 1, ...): position, single or pair, slot of the first point out
    rest, ejected, valid = jax.vmap(lambda row, slot: jax.vmap(lambda two: jax.vmap(
        lambda offset: exchange(row, slot, offset, two))(offsets))(pair))(grown, j)
    row_of = jnp.broadcast_to(q[:, None, None], valid.shape)
    priced, penalty = (x.reshape(valid.shape) for x in jax.vmap(
        lambda r, a: route_cost_and_penalty(r, at_row(inst, a), policy))(
            rest.reshape(-1, slots), row_of.ravel()))
    fits, calm = _within(pool, row_of, priced, penalty, inst, budget)
    ok = chosen[:, None, None] & valid & fits
    ok = ok & jnp.where(ok[:, 0].any(), ~pair, pair)[None, :, None]  # a single if any
    use = jnp.where((ok & calm).any(), ok & calm, ok)
    hardness = pool.failed[ejected].sum(axis=-1)
    least = jnp.min(jnp.where(use, hardness, jnp.iinfo(jnp.int32).max))
    best = jnp.argmin(jnp.where(use & (hardness == least), priced - costs[row_of], jnp.inf))
    p, _, _ = jnp.unravel_index(best, valid.shape)
    row = q[p]
    return (routes.at[row].set(rest.reshape(-1, slots)[best]),
            costs.at[row].set(priced.ravel()[best]),
            pool.penalties.at[row].set(penalty.ravel()[best]), ejected.reshape(-1, 2)[best],
            ok.any())


def _step(pool: _Pool, closed, inst: Instance, policy: str, budget: _Budget) -> _Pool:
    """One step of the pool (see the module)."""
    top = pool.count - 1
    node = pool.nodes[top]
    *placement, placed = _placements(pool, node, closed, inst, policy, budget)
    *exchange, ejected, swapped = _exchanges(pool, node, closed, inst, policy, budget)
    index = jnp.arange(pool.nodes.shape[0])
    pushed = pool.nodes.at[top].set(ejected[0]).at[pool.count].set(ejected[1], mode="drop")
    bottom = jnp.where(index == 0, node, jnp.where(index < pool.count,
                                                   jnp.roll(pool.nodes, 1), pool.nodes))
    pick = lambda a, b, c: jnp.where(placed, a, jnp.where(swapped, b, c))  # noqa: E731
    routes, costs, penalties = (pick(a, b, c) for a, b, c in zip(
        placement, exchange, (pool.routes, pool.costs, pool.penalties)))
    return _Pool(routes=routes, costs=costs, penalties=penalties,
                 nodes=pick(pool.nodes, pushed, bottom),
                 count=pick(top, pool.count + (ejected[1] > 0), pool.count),
                 failed=pool.failed.at[node].add((~placed).astype(jnp.int32)),
                 steps=pool.steps + 1)


def remove_route(routes: jax.Array, key: jax.Array, inst: Instance, policy: str, steps: int,
                 active: jax.Array | bool = True) -> tuple[jax.Array, jax.Array]:
    """(the solution (R, L) with a random route emptied and its points placed back by the
    ejection pool (the module's), at most ``steps`` steps, at the budget of the solution's
    own cost (preferring moves that keep its window penalties at or under the solution's);
    the points still in the pool then placed where they cost least, into the emptied route
    only where no other route has room; () int32 how many were still in the pool). With
    ``active`` False, or a single route, the solution as given.

    Args:
        routes: (R, L) int32 a solution with at least one non-empty route.
        key: PRNG key choosing the route.
        inst: the run's instance.
        policy: timing policy (static).
        steps: the most steps of the pool (static bound of the loop).
        active: whether to remove a route (may be traced).
    """
    rows, slots = routes.shape
    size = lengths(routes)
    # Weights 1 / size², small routes first, as logits: no sum whose rounding could depend
    # on the batch decides the draw.
    row = jax.random.categorical(key, jnp.where(size > 0, -2.0 * jnp.log(
        jnp.maximum(size, 1).astype(jnp.float32)), -jnp.inf))
    active = active & ((size > 0).sum() > 1)
    costs, penalties = route_costs_and_penalties(routes, inst, policy)
    # The penalties' sum may differ by rounding alone (float32, added in another order).
    budget = _Budget(ordered_sum(costs), ordered_sum(penalties) * (1 + 1e-6) + 1e-5)
    closed = jnp.arange(rows) == row
    emptied = routes.at[row].set(0)
    index = jnp.arange(inst.n)
    nodes = jnp.where(index < size[row],  # the route's first point on top
                      routes[row][jnp.clip(size[row] - 1 - index, 0, slots - 1)], 0)
    idle, _ = route_cost_and_penalty(emptied[row], at_row(inst, row), policy)
    pool = _Pool(emptied, costs.at[row].set(idle), penalties.at[row].set(0.0), nodes,
                 jnp.where(active, size[row], 0), jnp.zeros(inst.n + 1, jnp.int32),
                 varying(jnp.zeros((), jnp.int32), routes))
    pool = jax.lax.while_loop(lambda p: (p.count > 0) & (p.steps < steps),
                              lambda p: _step(p, closed, inst, policy, budget), pool)
    placed = inserted_all(pool.routes, pool.nodes, pool.count, (size > 0) | closed, closed,
                          inst, policy)
    return jnp.where(active, placed, routes), pool.count


def removal_start(routes: jax.Array, cost: jax.Array, key: jax.Array, inst: Instance,
                  policy: str, steps: int, wanted: jax.Array | bool = True
                  ) -> tuple[jax.Array, jax.Array]:
    """The start of a generation's child by route removal: a feasible member of a population
    (N, R, L) of penalised costs ``cost`` (N,) with the fewest routes, drawn at random among
    them, after :func:`remove_route`. Returns its routes (R, L) and whether it is one (not
    where ``wanted`` is False, no member is feasible, or the fewest routes are one or already
    the fleet lower bound: then the pool takes no step)."""
    k_member, k_route = jax.random.split(key)
    fleet = jax.vmap(lambda r: (lengths(r) > 0).sum())(routes)
    ok = cost < inst.weight
    fewest = jnp.min(jnp.where(ok, fleet, jnp.iinfo(jnp.int32).max))
    eligible = ok & (fleet == fewest)
    member = jnp.argmax(jnp.where(eligible, jax.random.uniform(k_member, fleet.shape), -1.0))
    active = wanted & eligible.any() & (fewest > 1) & (
        True if inst.fleet_floor is None else fewest > inst.fleet_floor)
    start, _ = remove_route(routes[member], k_route, inst, policy, steps, active)
    return start, active
