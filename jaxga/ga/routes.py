"""One route's timing in JAX, point by point, for the timing policies of SPEC 3.

A route grows one point at a time (:func:`extend`); its penalised cost is read off when it is
closed (:func:`route_cost`). The same step serves the two splits and the NNC construction.

- ``wait``: take off to reach the first point as its window opens, start at
  ``max(arrival, s)``; penalty, violations and their size accumulate along the route.
- ``no_wait``: starts are the take-off time plus fixed offsets. The best take-off is chosen
  exactly, as in the oracle, among a fixed candidate set that contains every kink of the
  (convex, piecewise-linear) criteria: ``bound - offset`` for every window bound of every
  point of the tour, and 0. :class:`TakeoffScan` evaluates all candidates at once.
- ``flexible``: starts ``b_k = offset_k + c_k`` with ``0 <= c_1 <= ... <= c_m``; the same
  candidate values carry a dynamic program of prefix minima (:class:`StartScan`), exact as in
  the oracle. A route that fits no tolerance schedule falls back to the ``wait`` schedule.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from .instance import Instance

# float32 slack: seconds for starts against window bounds, a fraction for the battery.
TIME_TOL = 1e-3
BATTERY_TOL = 1e-6
POLICIES = ("wait", "no_wait", "flexible")


class RouteState(NamedTuple):
    """A route under construction (all fields shape ())."""

    last: jax.Array     # int32 node of the last point; 0 while empty
    size: jax.Array     # int32 number of points
    dist: jax.Array     # metres flown so far, return leg excluded
    service: jax.Array  # seconds of inspection
    wait: jax.Array     # seconds hovered before starts
    clock: jax.Array    # end of the last inspection under the wait schedule, seconds
    offset: jax.Array   # end of the last inspection without any waiting, seconds after take-off
    penalty: jax.Array  # yuan of window penalties (wait schedule)
    count: jax.Array    # starts outside their tolerance window (wait schedule)
    excess: jax.Array   # seconds outside tolerance of those starts (wait schedule)
    lo: jax.Array       # no_wait: earliest take-off keeping every start >= S;
                        # flexible: earliest c_k keeping every start >= S
    hi: jax.Array       # latest take-off keeping every start <= E (no_wait)
    fits: jax.Array     # bool: some flexible schedule keeps every start in tolerance


class StartScan(NamedTuple):
    """The ``flexible`` dynamic program over candidate values of ``c``, shape (C,) each,
    candidates ascending."""

    times: jax.Array    # candidate values of c (start minus no-wait arrival), >= 0
    owner: jax.Array    # int32 tour position whose window bound made the candidate (-1: none)
    bound: jax.Array    # that bound, seconds: the owner's start at this candidate, exactly
    best: jax.Array     # least penalty of the points so far with the last point's c <= times
    first: jax.Array    # c of the first point in that (earliest) optimum


class TakeoffScan(NamedTuple):
    """The ``no_wait`` criteria at every candidate take-off time, shape (C,) each."""

    times: jax.Array    # candidate take-off times, seconds >= 0
    owner: jax.Array    # int32 tour position whose window bound made the candidate (-1: none)
    bound: jax.Array    # that bound, seconds: the owner's start at this candidate, exactly
    excess: jax.Array   # seconds outside tolerance windows, summed over the route
    penalty: jax.Array  # window penalty, yuan
    count: jax.Array    # starts outside tolerance (beyond TIME_TOL)
    flagged: jax.Array  # seconds outside tolerance of those starts


def empty_route() -> RouteState:
    """A route with no point yet."""
    zero = jnp.zeros((), jnp.float32)
    izero = jnp.zeros((), jnp.int32)
    return RouteState(izero, izero, zero, zero, zero, zero, zero, zero, zero, zero, zero,
                      jnp.full((), jnp.inf, jnp.float32), jnp.ones((), bool))


def window_penalty(start, node, inst: Instance):
    """Formula (5) at ``start`` for ``node``, yuan."""
    p = inst.params
    return (p.early_per_s * jnp.maximum(inst.window_start[node] - start, 0.0)
            + p.late_per_s * jnp.maximum(start - inst.window_end[node], 0.0))


def _outside(start, node, inst: Instance):
    """(raw seconds outside the tolerance window, whether beyond the tolerance slack)."""
    below = inst.tolerance_start[node] - start
    above = start - inst.tolerance_end[node]
    raw = jnp.maximum(below, 0.0) + jnp.maximum(above, 0.0)
    return raw, (below > TIME_TOL) | (above > TIME_TOL)


def extend(route: RouteState, node, inst: Instance, policy: str) -> tuple[RouteState, jax.Array]:
    """Append ``node`` to ``route``.

    Returns:
        The extended route, and the arrival at ``node``: seconds under ``wait``, the offset
        from take-off without waiting under ``no_wait`` and ``flexible``.
    """
    if policy not in POLICIES:
        raise ValueError(f"policy: must be one of {POLICIES} (got {policy!r})")
    first = route.size == 0
    leg = inst.travel[route.last, node]
    offset = jnp.where(first, leg, route.offset + leg)
    depart = jnp.maximum(inst.window_start[node] - leg, 0.0)
    arrival = jnp.where(first, depart + leg, route.clock + leg)
    start = jnp.maximum(arrival, inst.window_start[node])
    raw, flag = _outside(start, node, inst)
    lo_start = jnp.maximum(route.lo, inst.tolerance_start[node] - offset)
    extended = route._replace(
        last=jnp.asarray(node, jnp.int32), size=route.size + 1,
        dist=route.dist + inst.distances[route.last, node],
        service=route.service + inst.service[node],
        wait=route.wait + (start - arrival), clock=start + inst.service[node],
        offset=offset + inst.service[node],
        penalty=route.penalty + window_penalty(start, node, inst),
        count=route.count + flag, excess=route.excess + jnp.where(flag, raw, 0.0),
        lo=lo_start,
        hi=jnp.minimum(route.hi, inst.tolerance_end[node] - offset),
        fits=route.fits & (lo_start <= inst.tolerance_end[node] - offset + TIME_TOL),
    )
    return extended, arrival if policy == "wait" else offset


def battery(route: RouteState, wait, inst: Instance):
    """Fraction of a battery the closed route uses (return leg included), hovering ``wait``
    seconds besides its inspections."""
    p = inst.params
    flight = (route.dist + inst.distances[route.last, 0]) / p.speed
    return flight / p.cruise_limit + (route.service + wait) / p.hover_limit


def is_feasible(route: RouteState, scan, inst: Instance, policy: str):
    """Whether the closed route breaks no constraint. ``scan`` is the route's take-off or
    start scan; without one, a ``flexible`` route's battery is judged by its wait schedule."""
    if policy == "wait":
        windows_ok = route.count == 0
    elif policy == "no_wait":
        windows_ok = route.lo <= route.hi + TIME_TOL
    else:
        windows_ok = route.fits
    wait = route.wait if scan is None else window_terms(route, scan, policy)[3]
    return windows_ok & (battery(route, wait, inst) <= 1.0 + BATTERY_TOL)


def candidates(arrival_offsets, tour_nodes, inst: Instance, policy: str):
    """The empty scan (None under ``wait``) of a route whose points would be reached at
    ``arrival_offsets`` (seconds after take-off without waiting, shape (n,)) if it ran over
    the whole tour: candidate values ``bound - offset`` for every window bound, and 0."""
    if policy == "wait":
        return None
    n = tour_nodes.shape[0]
    bounds = jnp.stack([inst.tolerance_start[tour_nodes], inst.window_start[tour_nodes],
                        inst.window_end[tour_nodes], inst.tolerance_end[tour_nodes]])
    raw = jnp.concatenate([(bounds - arrival_offsets).ravel(), jnp.zeros((1,), jnp.float32)])
    # A candidate clipped to 0 no longer puts its owner on its bound.
    owner = jnp.where(raw >= 0.0, jnp.concatenate([jnp.tile(jnp.arange(n), 4), jnp.array([-1])]), -1)
    bound = jnp.concatenate([bounds.ravel(), jnp.zeros((1,), jnp.float32)])
    times = jnp.maximum(raw, 0.0)
    if policy == "flexible":
        order = jnp.argsort(times, stable=True)
        times, owner, bound = times[order], owner[order], bound[order]
        return StartScan(times, owner.astype(jnp.int32), bound, jnp.zeros_like(times), times)
    zeros = jnp.zeros_like(times)
    return TakeoffScan(times, owner.astype(jnp.int32), bound, zeros, zeros, zeros, zeros)


def accumulate(scan, arrival, node, position, inst: Instance):
    """Add the point ``node`` (at tour position ``position``), reached ``arrival`` seconds after
    take-off without waiting, to a route's scan (None under ``wait``).

    At the candidates its own window bounds made, the point starts exactly on the bound: the
    float32 sum ``(bound - arrival) + arrival`` may miss it by a rounding, which would break
    the ties between equally good schedules that the earliest-schedule rule relies on.
    """
    if scan is None:
        return None
    start = jnp.where(scan.owner == position, scan.bound, scan.times + arrival)
    if isinstance(scan, StartScan):
        inside = ((start >= inst.tolerance_start[node] - TIME_TOL)
                  & (start <= inst.tolerance_end[node] + TIME_TOL))
        value = jnp.where(inside, window_penalty(start, node, inst), jnp.inf) + scan.best
        best = jax.lax.cummin(value)
        # The earliest candidate attaining each prefix minimum: where the minimum last fell.
        before = jnp.concatenate([jnp.full((1,), jnp.inf, value.dtype), best[:-1]])
        index = jnp.arange(value.shape[0])
        argmin = jax.lax.cummax(jnp.where(value < before, index, 0))
        return scan._replace(best=best, first=scan.first[argmin])
    raw, flag = _outside(start, node, inst)
    return scan._replace(
        excess=scan.excess + raw,
        penalty=scan.penalty + window_penalty(start, node, inst),
        count=scan.count + flag,
        flagged=scan.flagged + jnp.where(flag, raw, 0.0),
    )


def best_takeoff(scan: TakeoffScan):
    """Index of the oracle's choice: least excess, then least penalty, then earliest."""
    least = scan.excess <= scan.excess.min() + TIME_TOL
    penalty = jnp.where(least, scan.penalty, jnp.inf)
    cheapest = least & (penalty <= penalty.min() * (1 + 1e-6) + 1e-5)
    return jnp.argmin(jnp.where(cheapest, scan.times, jnp.inf))


def window_terms(route: RouteState, scan, policy: str):
    """(penalty, violations, seconds outside tolerance, seconds hovered waiting) of the closed
    route's chosen schedule."""
    if policy == "wait":
        return route.penalty, route.count, route.excess, route.wait
    if policy == "no_wait":
        k = best_takeoff(scan)
        return scan.penalty[k], scan.count[k], scan.flagged[k], jnp.zeros((), jnp.float32)
    optimum = scan.best[-1]
    k = jnp.argmax(scan.best <= optimum + TIME_TOL * jnp.maximum(1.0, jnp.abs(optimum)))
    waited = scan.times[k] - scan.first[k]
    pick = lambda a, b: jnp.where(route.fits, a, b)  # noqa: E731
    zero = jnp.zeros((), jnp.float32)
    return (pick(optimum, route.penalty), pick(zero, route.count), pick(zero, route.excess),
            pick(waited, route.wait))


def route_cost(route: RouteState, scan, inst: Instance, policy: str):
    """Penalised cost of the closed route (C_e + C_d d + C_h A + penalties + infeasibility)."""
    p = inst.params
    penalty, count, excess, wait = window_terms(route, scan, policy)
    use = battery(route, wait, inst)
    over = use > 1.0 + BATTERY_TOL
    distance = route.dist + inst.distances[route.last, 0]
    cost = p.fixed + p.flight_per_m * distance + p.hover_per_s * route.service + penalty
    size = excess / inst.horizon + jnp.where(over, use - 1.0, 0.0)
    return cost + inst.weight * (count + over + size)


def fleet_penalty(routes, inst: Instance):
    """Infeasibility penalty of using ``routes`` UAVs when the fleet has ``T``."""
    excess = routes - inst.params.fleet
    return jnp.where(excess > 0, inst.weight * (1.0 + excess), 0.0)
