"""One route's timing in JAX, point by point, for the timing policies of SPEC 3.

A route grows one point at a time (:func:`extend`); its penalised cost is read off when it is
closed (:func:`route_cost`). The same step serves the two splits and the NNC construction.

- ``wait``: take off to reach the first point as its window opens, start at
  ``max(arrival, s)``; penalty, violations and their size accumulate along the route.
- ``no_wait``: starts are the take-off time plus fixed offsets. The best take-off is chosen
  exactly, as in the oracle, among a fixed candidate set that contains every kink of the
  (convex, piecewise-linear) criteria: ``bound - offset`` for every window bound of every
  point of the tour, and 0. :class:`TakeoffScan` evaluates all candidates at once.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from .instance import Instance

# float32 slack: seconds for starts against window bounds, a fraction for the battery.
TIME_TOL = 1e-3
BATTERY_TOL = 1e-6
POLICIES = ("wait", "no_wait")


class RouteState(NamedTuple):
    """A route under construction (all fields shape ())."""

    last: jax.Array     # int32 node of the last point; 0 while empty
    size: jax.Array     # int32 number of points
    dist: jax.Array     # metres flown so far, return leg excluded
    service: jax.Array  # seconds of inspection
    wait: jax.Array     # seconds hovered before starts
    clock: jax.Array    # end of the last inspection: seconds (wait), offset from take-off (no_wait)
    penalty: jax.Array  # yuan of window penalties (wait)
    count: jax.Array    # starts outside their tolerance window (wait)
    excess: jax.Array   # seconds outside tolerance of those starts (wait)
    lo: jax.Array       # earliest take-off keeping every start >= S (no_wait)
    hi: jax.Array       # latest take-off keeping every start <= E (no_wait)


class TakeoffScan(NamedTuple):
    """The ``no_wait`` criteria at every candidate take-off time, shape (C,) each."""

    times: jax.Array    # candidate take-off times, seconds >= 0
    excess: jax.Array   # seconds outside tolerance windows, summed over the route
    penalty: jax.Array  # window penalty, yuan
    count: jax.Array    # starts outside tolerance (beyond TIME_TOL)
    flagged: jax.Array  # seconds outside tolerance of those starts


def empty_route() -> RouteState:
    """A route with no point yet."""
    zero = jnp.zeros((), jnp.float32)
    izero = jnp.zeros((), jnp.int32)
    return RouteState(izero, izero, zero, zero, zero, zero, zero, zero, zero, zero,
                      jnp.full((), jnp.inf, jnp.float32))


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
        from take-off under ``no_wait``.
    """
    first = route.size == 0
    leg = inst.travel[route.last, node]
    common = dict(last=jnp.asarray(node, jnp.int32), size=route.size + 1,
                  dist=route.dist + inst.distances[route.last, node],
                  service=route.service + inst.service[node])
    if policy == "wait":
        depart = jnp.maximum(inst.window_start[node] - leg, 0.0)
        arrival = jnp.where(first, depart + leg, route.clock + leg)
        start = jnp.maximum(arrival, inst.window_start[node])
        raw, flag = _outside(start, node, inst)
        return route._replace(
            **common, wait=route.wait + (start - arrival), clock=start + inst.service[node],
            penalty=route.penalty + window_penalty(start, node, inst),
            count=route.count + flag, excess=route.excess + jnp.where(flag, raw, 0.0),
        ), arrival
    if policy == "no_wait":
        arrival = jnp.where(first, leg, route.clock + leg)
        return route._replace(
            **common, clock=arrival + inst.service[node],
            lo=jnp.maximum(route.lo, inst.tolerance_start[node] - arrival),
            hi=jnp.minimum(route.hi, inst.tolerance_end[node] - arrival),
        ), arrival
    raise ValueError(f"policy: must be one of {POLICIES} (got {policy!r})")


def battery(route: RouteState, inst: Instance):
    """Fraction of a battery the closed route uses (return leg included)."""
    p = inst.params
    flight = (route.dist + inst.distances[route.last, 0]) / p.speed
    return flight / p.cruise_limit + (route.service + route.wait) / p.hover_limit


def is_feasible(route: RouteState, inst: Instance, policy: str):
    """Whether the closed route breaks no constraint (``no_wait``: some take-off fits)."""
    windows_ok = route.count == 0 if policy == "wait" else route.lo <= route.hi + TIME_TOL
    return windows_ok & (battery(route, inst) <= 1.0 + BATTERY_TOL)


def takeoff_candidates(arrival_offsets, tour_nodes, inst: Instance) -> TakeoffScan:
    """An empty :class:`TakeoffScan` for a route whose points would arrive at
    ``arrival_offsets`` (seconds after take-off, shape (n,)) if it ran over the whole tour."""
    bounds = jnp.stack([inst.tolerance_start[tour_nodes], inst.window_start[tour_nodes],
                        inst.window_end[tour_nodes], inst.tolerance_end[tour_nodes]])
    times = jnp.concatenate([jnp.maximum((bounds - arrival_offsets).ravel(), 0.0),
                             jnp.zeros((1,), jnp.float32)])
    zeros = jnp.zeros_like(times)
    return TakeoffScan(times, zeros, zeros, zeros, zeros)


def accumulate(scan: TakeoffScan, arrival, node, inst: Instance) -> TakeoffScan:
    """Add the point ``node``, reached ``arrival`` seconds after take-off, at every candidate."""
    start = scan.times + arrival
    raw, flag = _outside(start, node, inst)
    return TakeoffScan(
        times=scan.times,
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


def window_terms(route: RouteState, scan: TakeoffScan | None):
    """(penalty, violations, seconds outside tolerance) of the closed route's starts."""
    if scan is None:
        return route.penalty, route.count, route.excess
    k = best_takeoff(scan)
    return scan.penalty[k], scan.count[k], scan.flagged[k]


def route_cost(route: RouteState, scan: TakeoffScan | None, inst: Instance):
    """Penalised cost of the closed route (C_e + C_d d + C_h A + penalties + infeasibility)."""
    p = inst.params
    penalty, count, excess = window_terms(route, scan)
    use = battery(route, inst)
    over = use > 1.0 + BATTERY_TOL
    distance = route.dist + inst.distances[route.last, 0]
    cost = p.fixed + p.flight_per_m * distance + p.hover_per_s * route.service + penalty
    size = excess / inst.horizon + jnp.where(over, use - 1.0, 0.0)
    return cost + inst.weight * (count + over + size)


def fleet_penalty(routes, inst: Instance):
    """Infeasibility penalty of using ``routes`` UAVs when the fleet has ``T``."""
    excess = routes - inst.params.fleet
    return jnp.where(excess > 0, inst.weight * (1.0 + excess), 0.0)
