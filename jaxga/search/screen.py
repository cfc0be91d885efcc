"""Constant-time estimates of the moves' gains, to choose which ones to price exactly.

Pricing a move exactly re-times its routes (O(L) each, :func:`jaxga.search.moves.price`);
the estimate here reads only the edges a move removes and adds (HGS's constant-time move
evaluation, Vidal et al. 2012) and the window cost of the points that get a new predecessor,
each started at ``max(arrival, s)`` after its new predecessor's end in the current
schedule. Under ``wait`` and ``flexible`` that schedule is the route's own (under
``flexible`` the earliest optimal schedule, :func:`jaxga.search.timing.flexible_starts`);
under ``no_wait`` each end is the earliest the tolerance windows allow (a start may precede
its agreed window there), so the estimate is optimistic where starting early can pay. The local search
prices exactly only the moves of largest estimated gain (:mod:`jaxga.search.local_search`),
so an estimate's error costs search quality, never exactness. With several centres or UAV
types the schedule is each route's own UAV's, and the estimates read the first centre (the
depot's edges) and the first type's numbers (its rates and speed).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..ga.instance import Instance, at_row, flight_time, origin_of, ready_of
from ..ga.loops import varying
from ..ga.windows import TIME_TOL
from .moves import Context
from .timing import flexible_starts


class Schedule(NamedTuple):
    """The current solution as linked nodes, with the schedule the estimates read (see the
    module docstring); shape (n + 1,) each, node 0 the depot."""

    pred: jax.Array   # int32 previous node (0: the depot)
    succ: jax.Array   # int32 next node (0: the depot)
    end: jax.Array    # float32 end of the node's inspection, seconds (0 for the depot)
    start: jax.Array  # float32 start of the node's inspection, seconds


def schedule(routes: jax.Array, ctx: Context, inst: Instance, policy: str) -> Schedule:
    """The links, starts and ends of every node of a solution (R, L); see the module
    docstring for the schedule of each policy."""
    n = inst.n
    on = routes > 0
    previous = jnp.concatenate([jnp.zeros_like(routes[:, :1]), routes[:, :-1]], axis=1)
    following = jnp.concatenate([routes[:, 1:], jnp.zeros_like(routes[:, :1])], axis=1)

    def times(route, before, row):
        at = at_row(inst, row)  # the row's UAV: where it starts, its centre and speed

        def step(clock, x):
            node, prev, active = x
            arrival = jnp.where(prev == 0, ready_of(at) + flight_time(at, origin_of(at), node),
                                clock + flight_time(at, prev, node))
            start = jnp.maximum(arrival, inst.window_start[node])
            served = start
            if inst.warp is not None:  # the start stays late; the points after it are not
                late = start > inst.tolerance_end[node] + TIME_TOL
                served = jnp.where(inst.warp & late, inst.tolerance_end[node], start)
            # The first point's take-off waits on the ground for free.
            earliest = jnp.where(prev == 0, start, jnp.maximum(arrival, inst.tolerance_start[node]))
            end = (served if policy == "wait" else earliest) + inst.service[node]
            return jnp.where(active, end, clock), (start, end)
        return jax.lax.scan(step, varying(jnp.zeros((), jnp.float32), route),
                            (route, before, route > 0))[1]

    rows = jnp.arange(routes.shape[0])
    if policy == "flexible":
        start = jax.vmap(lambda r, k: flexible_starts(r, at_row(inst, k)))(routes, rows)
        end = start + inst.service[routes]
    else:
        start, end = jax.vmap(times)(routes, previous, rows)
    target = jnp.where(on, routes, n + 1).ravel()

    def put(values):
        return jnp.zeros(n + 1, values.dtype).at[target].set(values.ravel(), mode="drop")

    return Schedule(pred=put(previous), succ=put(following), end=put(end), start=put(start))


def _window(node, start, inst: Instance):
    """Window penalty plus infeasibility terms of starting ``node`` at ``start``, yuan."""
    p = inst.params
    penalty = (p.early_per_s * jnp.maximum(inst.window_start[node] - start, 0.0)
               + p.late_per_s * jnp.maximum(start - inst.window_end[node], 0.0))
    out = (jnp.maximum(inst.tolerance_start[node] - start, 0.0)
           + jnp.maximum(start - inst.tolerance_end[node], 0.0))
    # By the reciprocal: XLA turns a division by a run's scalar into a product with its
    # reciprocal in some batch shapes, not others, and a run must rank moves alike in any batch.
    return penalty + jnp.where(out > TIME_TOL, inst.weight * (1.0 + out * (1.0 / inst.horizon)),
                               0.0)


def _follow(sched: Schedule, before, node, inst: Instance):
    """Window cost change of ``node`` (0: none) when it comes right after ``before``."""
    start = jnp.maximum(sched.end[before] + inst.travel[before, node], inst.window_start[node])
    change = _window(node, start, inst) - _window(node, sched.start[node], inst)
    return jnp.where(node > 0, change, 0.0)


class Estimator(NamedTuple):
    """What the estimates read."""

    routes: jax.Array
    ctx: Context
    sched: Schedule
    inst: Instance
    max_routes: int | jax.Array


def _edges(e: Estimator, removed, added):
    d = e.inst.distances
    return e.inst.params.flight_per_m * (sum(d[a, b] for a, b in removed)
                                         - sum(d[a, b] for a, b in added))


def relocate(u, v, e: Estimator, span, before):
    """Estimated gain of :func:`jaxga.search.moves.relocate`, yuan (-inf: surely invalid)."""
    w_, s, ctx, p = e.ctx.where, e.sched, e.ctx, e.inst.params
    ru, pu, rv, pv = w_.row[u], w_.col[u], w_.row[v], w_.col[v]
    lu, lv = ctx.size[ru], ctx.size[jnp.maximum(rv, 0)]
    w = e.routes[ru, jnp.minimum(pu + span - 1, ctx.slots - 1)]
    a = jnp.where(before, s.pred[v], v)
    b = jnp.where(before, v, jnp.where(v > 0, s.succ[v], 0))
    emptied = (s.pred[u] == 0) & (s.succ[w] == 0)
    opened = v == 0
    gain = (_edges(e, [(s.pred[u], u), (w, s.succ[w]), (a, b)],
                   [(s.pred[u], s.succ[w]), (a, u), (w, b)])
            + p.fixed * (emptied.astype(jnp.float32) - opened)
            - _follow(s, a, u, e.inst))
    same = ru == rv
    used = (ctx.size > 0).sum()
    valid = ((rv >= 0) & (u != v) & (pu + span <= lu) & ~(same & (pv >= pu) & (pv < pu + span))
             & (same | (lv + span <= ctx.slots)) & (used + opened - emptied <= e.max_routes)
             & ~(before & (v == 0)))
    return jnp.where(valid, gain, -jnp.inf)


def swap(u, v, e: Estimator, span_u, span_v):
    """Estimated gain of :func:`jaxga.search.moves.swap`, yuan (-inf: surely invalid)."""
    w_, s, ctx = e.ctx.where, e.sched, e.ctx
    ru, pu, rv, pv = w_.row[u], w_.col[u], w_.row[v], w_.col[v]
    lu, lv = ctx.size[ru], ctx.size[jnp.maximum(rv, 0)]
    last_u = e.routes[ru, jnp.minimum(pu + span_u - 1, ctx.slots - 1)]
    last_v = e.routes[rv, jnp.minimum(pv + span_v - 1, ctx.slots - 1)]
    pu_, su, pv_, sv = s.pred[u], s.succ[last_u], s.pred[v], s.succ[last_v]
    gain = (_edges(e, [(pu_, u), (last_u, su), (pv_, v), (last_v, sv)],
                   [(pu_, v), (last_v, su), (pv_, u), (last_u, sv)])
            - _follow(s, pu_, v, e.inst) - _follow(s, pv_, u, e.inst))
    apart = jnp.where(pu < pv, pu + span_u <= pv, pv + span_v <= pu)
    fits = (lu - span_u + span_v <= ctx.slots) & (lv - span_v + span_u <= ctx.slots)
    valid = ((u != v) & (v != 0) & (pu + span_u <= lu) & (pv + span_v <= lv)
             & jnp.where(ru == rv, apart, fits))
    return jnp.where(valid, gain, -jnp.inf)


def two_opt(u, v, e: Estimator):
    """Estimated gain of :func:`jaxga.search.moves.two_opt`, yuan."""
    w_, s = e.ctx.where, e.sched
    first = jnp.where(w_.col[u] < w_.col[v], u, v)
    last = jnp.where(w_.col[u] < w_.col[v], v, u)
    x, y = s.succ[first], s.succ[last]
    gain = _edges(e, [(first, x), (last, y)], [(first, last), (x, y)]) - _follow(s, first, last,
                                                                                  e.inst)
    return jnp.where((w_.row[u] == w_.row[v]) & (u != v) & (v != 0), gain, -jnp.inf)


def two_opt_star(u, v, e: Estimator, before):
    """Estimated gain of :func:`jaxga.search.moves.two_opt_star`, yuan."""
    w_, s, ctx, p = e.ctx.where, e.sched, e.ctx, e.inst.params
    ru, pu, rv, pv = w_.row[u], w_.col[u], w_.row[v], w_.col[v]
    lu, lv = ctx.size[ru], ctx.size[jnp.maximum(rv, 0)]
    su = s.succ[u]
    used = (ctx.size > 0).sum()
    # before: u -> v, pred(v) -> succ(u); after: u -> succ(v), v -> succ(u)
    a = jnp.where(before, s.pred[v], v)
    b = jnp.where(before, v, jnp.where(v > 0, s.succ[v], 0))
    change = jnp.where(before, p.fixed * ((a == 0) & (su == 0)).astype(jnp.float32),
                       -p.fixed * ((v == 0) & (su > 0)).astype(jnp.float32))
    cut = jnp.where(before, pv, pv + 1)
    gain = (_edges(e, [(u, su), (a, b)], [(u, b), (a, su)]) + change
            - _follow(s, u, b, e.inst) - _follow(s, a, su, e.inst))
    opened = (v == 0) & (su > 0)
    valid = ((rv >= 0) & (ru != rv) & (pu + 1 + lv - cut <= ctx.slots)
             & (cut + lu - pu - 1 <= ctx.slots) & (used + opened <= e.max_routes)
             & ~(before & (v == 0)))
    return jnp.where(valid, gain, -jnp.inf)


def two_opt_star_swap(u, v, e: Estimator):
    """Estimated gain of :func:`jaxga.search.moves.two_opt_star_swap`, yuan."""
    w_, s, ctx = e.ctx.where, e.sched, e.ctx
    ru, pu, rv, pv = w_.row[u], w_.col[u], w_.row[v], w_.col[v]
    lu, lv = ctx.size[ru], ctx.size[jnp.maximum(rv, 0)]
    su, x, sv = s.succ[u], s.pred[v], s.succ[v]
    px = s.pred[x]
    gain = (_edges(e, [(u, su), (px, x), (x, v), (v, sv)], [(u, x), (x, sv), (px, v), (v, su)])
            - _follow(s, u, x, e.inst) - _follow(s, x, sv, e.inst)
            - _follow(s, px, v, e.inst) - _follow(s, v, su, e.inst))
    valid = ((rv >= 0) & (v != 0) & (ru != rv) & (pv >= 1) & (pu + 1 + lv - pv <= ctx.slots)
             & (pv + lu - pu - 1 <= ctx.slots))
    return jnp.where(valid, gain, -jnp.inf)
