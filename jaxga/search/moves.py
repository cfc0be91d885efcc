"""The local search's moves, each a pure function of one solution and a pair of nodes.

A move of ``u`` relative to its neighbour ``v`` rewrites at most two routes, ``u``'s and
``v``'s. It is returned as a :class:`Proposal`: each new route is a list of flat indices into
the solution's ``(R, L)`` array (``-1`` for an empty slot), built from a few runs of
consecutive (or reversed) slots of the old routes, so that all candidates of a neighbourhood
are gathers on fixed-size arrays and are priced by re-timing only the routes they change
(:func:`price`). The moves are those of HGS (Vidal et al. 2012; Vidal 2022, HGS-CVRP):

- relocate of 1, 2 or 3 consecutive points starting at ``u``, after ``v`` or before it;
  ``v = 0`` (the depot) stands for the first empty route, so a move can open a UAV;
- swap of 1 or 2 consecutive points starting at ``u`` with 1 or 2 starting at ``v``;
- 2-opt inside a route: reverse the points after ``u`` up to ``v`` (or after ``v`` up to
  ``u``), so that ``u`` and ``v`` become consecutive;
- 2-opt*: exchange the tails of ``u``'s and ``v``'s routes, after ``v`` or from ``v`` on
  (with ``v = 0``, ``u``'s tail opens a route of its own);
- with several centres or UAV types, the exchange of two rows' routes (a row is a UAV, so
  a route changes the UAV that flies it);
- 2-opt* with a swap at the cut: the tails after ``u`` and after ``v`` are exchanged as by
  2-opt*, and ``v``'s predecessor changes sides with them (``u``'s route continues with it,
  ``v`` stays, followed by ``u``'s tail): a 2-opt* chained with an exchange of two
  consecutive points, which neither move alone reaches when its intermediate is infeasible.

Moving a route's last points away empties it, dropping its fixed cost: that is how the
number of UAVs falls inside the search. A move that would overflow L slots, or open more
than ``max_routes`` routes, is invalid.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..ga.instance import Instance, at_row
from ..ga.routes import fleet_penalty
from .routes import Where, lengths, locate
from .timing import route_cost


class Context(NamedTuple):
    """What the moves read of the current solution."""

    where: Where       # row and slot of every node (n + 1,)
    size: jax.Array    # (R,) int32 points per route
    slots: int         # L (static)


class Proposal(NamedTuple):
    """A move's new routes. Shapes for one move; a neighbourhood stacks them on a leading axis."""

    rows: jax.Array    # (2,) int32 the rows it rewrites (twice the same row inside a route)
    index: jax.Array   # (2, L) int32 flat indices into the old (R, L) array; -1: empty slot
    valid: jax.Array   # () bool


def context(routes: jax.Array, n: int) -> Context:
    """The :class:`Context` of a solution (R, L) of ``n`` points."""
    return Context(locate(routes, n), lengths(routes), routes.shape[1])


def _run(row, begin, length, slots):
    """Consecutive slots ``begin .. begin + length - 1`` of ``row``, as (start, length, step)."""
    return jnp.stack([row * slots + begin, jnp.maximum(length, 0), jnp.ones_like(row)])


def _reversed(row, first, last, slots):
    """Slots ``last`` down to ``first`` of ``row``, as (start, length, step)."""
    return jnp.stack([row * slots + last, jnp.maximum(last - first + 1, 0), -jnp.ones_like(row)])


def _splice(pieces, slots):
    """The flat indices (L,) of the route that concatenates ``pieces`` (P, 3), and its length."""
    start, length, step = pieces[:, 0], pieces[:, 1], pieces[:, 2]
    ends = jnp.cumsum(length)
    j = jnp.arange(slots)
    piece = jnp.minimum((j[:, None] >= ends[None, :]).sum(axis=1), pieces.shape[0] - 1)
    offset = j - (ends - length)[piece]
    index = start[piece] + step[piece] * offset
    return jnp.where(j < ends[-1], index, -1), ends[-1]


def _route(pieces, slots):
    """A new route from a list of pieces (at most four, or five for a swap inside a route),
    padded with empty pieces to four."""
    empty = jnp.zeros(3, jnp.int32)
    stacked = jnp.stack(list(pieces) + [empty] * (4 - len(pieces))).astype(jnp.int32)
    return _splice(stacked, slots)


def _pair(u, v, ctx: Context):
    w = ctx.where
    ru, pu, rv, pv = w.row[u], w.col[u], w.row[v], w.col[v]
    return ru, pu, rv, pv, ctx.size[ru], ctx.size[jnp.maximum(rv, 0)]


def _proposal(ru, rv, a, b, same, valid):
    """Rows and indices of a move; inside one route, the second row repeats the first."""
    rows = jnp.stack([ru, jnp.where(same, ru, rv)]).astype(jnp.int32)
    return Proposal(rows, jnp.stack([a, jnp.where(same, a, b)]), valid)


def relocate(u, v, ctx: Context, span, before) -> Proposal:
    """Move the ``span`` points from ``u`` on to just after ``v`` (``before``: just before;
    both may be traced)."""
    L = ctx.slots
    ru, pu, rv, pv, lu, lv = _pair(u, v, ctx)
    q = jnp.where(before, pv, pv + 1)     # the segment goes before slot q of v's route
    seg = _run(ru, pu, span, L)
    rest = _run(ru, pu + span, lu - pu - span, L)
    a, _ = _route([_run(ru, 0, pu, L), rest], L)
    b, lb = _route([_run(rv, 0, q, L), seg, _run(rv, q, lv - q, L)], L)
    forward, _ = _route([_run(ru, 0, q, L), seg, _run(ru, q, pu - q, L), rest], L)
    backward, _ = _route([_run(ru, 0, pu, L), _run(ru, pu + span, q - pu - span, L), seg,
                          _run(ru, q, lu - q, L)], L)
    same = ru == rv
    inside = jnp.where(q <= pu, forward, backward)
    valid = ((rv >= 0) & (u != v) & (pu + span <= lu)
             & ~(same & (pv >= pu) & (pv < pu + span)) & (same | (lb <= L))
             & ~(before & (v == 0)))
    return _proposal(ru, rv, jnp.where(same, inside, a), b, same, valid)


def swap(u, v, ctx: Context, span_u, span_v) -> Proposal:
    """Exchange the ``span_u`` points from ``u`` on with the ``span_v`` points from ``v`` on
    (both spans may be traced); inside one route the two segments must not overlap."""
    L = ctx.slots
    ru, pu, rv, pv, lu, lv = _pair(u, v, ctx)
    a, la = _route([_run(ru, 0, pu, L), _run(rv, pv, span_v, L),
                    _run(ru, pu + span_u, lu - pu - span_u, L)], L)
    b, lb = _route([_run(rv, 0, pv, L), _run(ru, pu, span_u, L),
                    _run(rv, pv + span_v, lv - pv - span_v, L)], L)
    u_first = pu < pv
    first, first_span = jnp.where(u_first, pu, pv), jnp.where(u_first, span_u, span_v)
    second, second_span = jnp.where(u_first, pv, pu), jnp.where(u_first, span_v, span_u)
    inside, _ = _route([_run(ru, 0, first, L), _run(ru, second, second_span, L),
                        _run(ru, first + first_span, second - first - first_span, L),
                        _run(ru, first, first_span, L),
                        _run(ru, second + second_span, lu - second - second_span, L)], L)
    same = ru == rv
    valid = ((u != v) & (v != 0) & (pu + span_u <= lu) & (pv + span_v <= lv)
             & jnp.where(same, first + first_span <= second, (la <= L) & (lb <= L)))
    return _proposal(ru, rv, jnp.where(same, inside, a), b, same, valid)


def two_opt(u, v, ctx: Context) -> Proposal:
    """Inside one route: reverse the points after the earlier of ``u``, ``v`` up to the later."""
    L = ctx.slots
    ru, pu, rv, pv, lu, _ = _pair(u, v, ctx)
    first, last = jnp.minimum(pu, pv), jnp.maximum(pu, pv)
    a, _ = _route([_run(ru, 0, first + 1, L), _reversed(ru, first + 1, last, L),
                   _run(ru, last + 1, lu - last - 1, L)], L)
    return _proposal(ru, rv, a, a, jnp.ones((), bool), (ru == rv) & (u != v) & (v != 0))


def two_opt_star(u, v, ctx: Context, before) -> Proposal:
    """Between two routes: ``u``'s head takes ``v``'s tail after ``v`` (``before``: from ``v``
    on; may be traced), and ``v``'s head takes ``u``'s tail."""
    L = ctx.slots
    ru, pu, rv, pv, lu, lv = _pair(u, v, ctx)
    cut = jnp.where(before, pv, pv + 1)
    a, la = _route([_run(ru, 0, pu + 1, L), _run(rv, cut, lv - cut, L)], L)
    b, lb = _route([_run(rv, 0, cut, L), _run(ru, pu + 1, lu - pu - 1, L)], L)
    valid = (rv >= 0) & (ru != rv) & (la <= L) & (lb <= L) & ~(before & (v == 0))
    return _proposal(ru, rv, a, b, jnp.zeros((), bool), valid)


def two_opt_star_swap(u, v, ctx: Context) -> Proposal:
    """Between two routes: ``u``'s head takes ``v``'s predecessor, then ``v``'s tail after
    ``v``; ``v``'s head up to before its predecessor takes ``v``, then ``u``'s tail."""
    L = ctx.slots
    ru, pu, rv, pv, lu, lv = _pair(u, v, ctx)
    a, la = _route([_run(ru, 0, pu + 1, L), _run(rv, pv - 1, 1, L),
                    _run(rv, pv + 1, lv - pv - 1, L)], L)
    b, lb = _route([_run(rv, 0, pv - 1, L), _run(rv, pv, 1, L),
                    _run(ru, pu + 1, lu - pu - 1, L)], L)
    valid = (rv >= 0) & (v != 0) & (ru != rv) & (pv >= 1) & (la <= L) & (lb <= L)
    return _proposal(ru, rv, a, b, jnp.zeros((), bool), valid)


def exchange(a, b, ctx: Context) -> Proposal:
    """Rows ``a`` and ``b`` trade routes: with several centres or UAV types, where a row is a
    UAV, each route changes the UAV that flies it (an empty row gives one a UAV unused so
    far). Invalid for a row with itself or two empty rows."""
    L = ctx.slots
    la, lb = ctx.size[a], ctx.size[b]
    to_a, _ = _route([_run(b, 0, lb, L)], L)
    to_b, _ = _route([_run(a, 0, la, L)], L)
    return _proposal(a, b, to_a, to_b, jnp.zeros((), bool), (a != b) & (la + lb > 0))


def exchanges(ctx: Context) -> Proposal:
    """Every :func:`exchange` of two rows a < b, stacked (R (R - 1) / 2,)."""
    a, b = jnp.triu_indices(ctx.size.shape[0], k=1)
    return jax.vmap(lambda i, j: exchange(i, j, ctx))(a.astype(jnp.int32), b.astype(jnp.int32))


class Priced(NamedTuple):
    """The priced moves of a neighbourhood, leading axis M."""

    gain: jax.Array    # (M,) decrease of the penalised cost, yuan; -inf where invalid
    rows: jax.Array    # (M, 2) int32 the rows each move rewrites
    routes: jax.Array  # (M, 2, L) int32 the new routes
    costs: jax.Array   # (M, 2) their penalised costs


def price(routes: jax.Array, costs: jax.Array, moves: Proposal, inst: Instance, policy: str,
          max_routes: int) -> Priced:
    """Price every move by re-timing the (at most 2) routes it changes.

    Args:
        routes: (R, L) int32 the current solution.
        costs: (R,) float32 penalised cost of each of its routes.
        moves: stacked proposals (M,).
        inst: the run's instance.
        policy: timing policy (static).
        max_routes: the most non-empty routes a solution may have (a number, or traced).
    """
    flat = routes.ravel()
    new = jnp.where(moves.index >= 0, flat[jnp.maximum(moves.index, 0)], 0)
    new_costs = jax.vmap(jax.vmap(lambda r, k: route_cost(r, at_row(inst, k), policy)))(
        new, moves.rows)
    ra, rb = moves.rows[:, 0], moves.rows[:, 1]
    two = ra != rb
    used_rows = lengths(routes) > 0
    used = used_rows.sum()
    opened = (new > 0).any(axis=2)
    after = (used - used_rows[ra] - jnp.where(two, used_rows[rb], False)
             + opened[:, 0] + jnp.where(two, opened[:, 1], False))
    before = costs[ra] + jnp.where(two, costs[rb], 0.0) + fleet_penalty(used, inst)
    now = new_costs[:, 0] + jnp.where(two, new_costs[:, 1], 0.0) + fleet_penalty(after, inst)
    valid = moves.valid & (after <= max_routes)
    return Priced(jnp.where(valid, before - now, -jnp.inf), moves.rows, new, new_costs)
