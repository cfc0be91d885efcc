"""Constant-time estimates of the moves' gains, to choose which ones to price exactly.

Pricing a move exactly re-times its routes (O(L) each, :func:`jaxga.search.moves.price`);
the estimate here reads only the edges a move removes and adds (HGS's constant-time move
evaluation, Vidal et al. 2012) and the window cost of the points that get a new predecessor,
each started at ``max(arrival, s)`` after its new predecessor's end in the current
schedule (a moved segment's end shifted as its first point's start). Under ``wait``, where
such a point keeps the points after it, it adds what its shift does to them, from
summaries of the current schedule that are read in constant time (:func:`_tail`): a later
start adds the late penalty of the late points it reaches (the shift goes on through points
that do not wait, and waiting absorbs it), of the first point it makes late, and the
infeasibility weight past the tolerance windows' forward slack (Savelsbergh's); an earlier
one takes back lateness, at most what those points carry. Without it, a move that takes a
point off a late route priced its gain as the metres alone: on a generated factory of 100
points, a swap of two points that removed 96 yuan of late penalty ranked 107th of its kind.
Under ``wait`` and ``flexible`` that schedule is the route's own (under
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
    # What a later or earlier arrival at the node does to it and the points after it, under
    # ``wait`` (see _tail; elsewhere 0, 0 and inf, inf: no effect): the late points and their
    # window cost, yuan, through the first that waits (which absorbs an earlier arrival);
    # seconds of delay the points not yet late, and the tolerance windows, absorb (waiting
    # included).
    late_count: jax.Array
    late_cost: jax.Array
    window_slack: jax.Array
    tolerance_slack: jax.Array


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
            return jnp.where(active, end, clock), (start, end, arrival)
        return jax.lax.scan(step, varying(jnp.zeros((), jnp.float32), route),
                            (route, before, route > 0))[1]

    rows = jnp.arange(routes.shape[0])
    if policy == "flexible":
        start = jax.vmap(lambda r, k: flexible_starts(r, at_row(inst, k)))(routes, rows)
        end = start + inst.service[routes]
    else:
        start, end, arrival = jax.vmap(times)(routes, previous, rows)
    target = jnp.where(on, routes, n + 1).ravel()

    def put(values):
        return jnp.zeros(n + 1, values.dtype).at[target].set(values.ravel(), mode="drop")

    if policy == "wait":
        tails = jax.vmap(lambda r, s, a: _summaries(r, s, a, inst))(routes, start, arrival)
    else:
        zero, never = jnp.zeros_like(start), jnp.full_like(start, jnp.inf)
        tails = (zero, zero, never, never)
    return Schedule(put(previous), put(following), put(end), put(start), *map(put, tails))


def _summaries(route, start, arrival, inst: Instance):
    """Per slot of a route (L,) under ``wait``, the :class:`Schedule`'s summaries of its point
    and the points after it, by a scan from the route's end (inputs (L,): node, start and
    arrival, seconds)."""
    def back(after, x):
        node, start, arrival = x
        count, cost, window, tolerance = after
        wait = jnp.maximum(start - arrival, 0.0)
        overdue = start - inst.window_end[node]
        late = overdue > TIME_TOL
        passes = wait <= TIME_TOL
        here = (jnp.where(passes, late + count, 0.0),
                jnp.where(passes, _window(node, start, inst) + cost, 0.0),
                wait + jnp.minimum(jnp.where(late, jnp.inf, -overdue), window),
                wait + jnp.minimum(inst.tolerance_end[node] - start, tolerance))
        here = tuple(jnp.where(node > 0, h, a) for h, a in zip(here, after))
        return here, here

    none = (jnp.zeros((), jnp.float32), jnp.zeros((), jnp.float32),
            jnp.full((), jnp.inf, jnp.float32), jnp.full((), jnp.inf, jnp.float32))
    return jax.lax.scan(back, varying(none, route), (route, start, arrival), reverse=True)[1]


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


def _start_after(sched: Schedule, before, node, inst: Instance, shift=0.0):
    """Seconds, ``node``'s start right after ``before``, whose end moves by ``shift``."""
    return jnp.maximum(sched.end[before] + shift + inst.travel[before, node],
                       inst.window_start[node])


def _follow(sched: Schedule, before, node, inst: Instance):
    """Window cost change of ``node`` (0: none) when it comes right after ``before``."""
    start = _start_after(sched, before, node, inst)
    change = _window(node, start, inst) - _window(node, sched.start[node], inst)
    return jnp.where(node > 0, change, 0.0)


def _shift(sched: Schedule, before, node, inst: Instance):
    """Seconds ``node``'s start moves when it comes right after ``before``."""
    return _start_after(sched, before, node, inst) - sched.start[node]


def _join(sched: Schedule, before, node, inst: Instance, shift=0.0):
    """Estimated cost change, yuan, of ``node`` (0: none) and the points after it, which it
    keeps, when it comes right after ``before``, whose end moves by ``shift`` seconds."""
    start = _start_after(sched, before, node, inst, shift)
    change = (_window(node, start, inst) - _window(node, sched.start[node], inst)
              + _tail(sched, node, start - sched.start[node], inst))
    return jnp.where(node > 0, change, 0.0)


def _tail(sched: Schedule, node, shift, inst: Instance):
    """Estimated cost change, yuan, of the points after ``node`` when its end moves by
    ``shift`` seconds, from the summaries of the point after it (see :class:`Schedule`)."""
    after = sched.succ[node]
    late = inst.params.late_per_s
    count, cost = sched.late_count[after], sched.late_cost[after]
    later = (late * (shift * count + jnp.maximum(shift - sched.window_slack[after], 0.0))
             + jnp.where(shift > sched.tolerance_slack[after] + TIME_TOL, inst.weight, 0.0))
    earlier = -jnp.minimum(cost, late * -shift * count)
    return jnp.where(after > 0, jnp.where(shift > 0, later, earlier), 0.0)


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
            - _follow(s, a, u, e.inst) - _join(s, s.pred[u], s.succ[w], e.inst)
            - _join(s, w, b, e.inst, _shift(s, a, u, e.inst)))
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
            - _follow(s, pu_, v, e.inst) - _follow(s, pv_, u, e.inst)
            - _join(s, last_v, su, e.inst, _shift(s, pu_, v, e.inst))
            - _join(s, last_u, sv, e.inst, _shift(s, pv_, u, e.inst)))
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
            - _join(s, u, b, e.inst) - _join(s, a, su, e.inst))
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
            - _follow(s, u, x, e.inst) - _join(s, x, sv, e.inst, _shift(s, u, x, e.inst))
            - _follow(s, px, v, e.inst) - _join(s, v, su, e.inst, _shift(s, px, v, e.inst)))
    valid = ((rv >= 0) & (v != 0) & (ru != rv) & (pv >= 1) & (pu + 1 + lv - pv <= ctx.slots)
             & (pv + lu - pu - 1 <= ctx.slots))
    return jnp.where(valid, gain, -jnp.inf)
