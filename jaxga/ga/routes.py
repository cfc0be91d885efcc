"""One route's timing in JAX, point by point, for the timing policies of docs/model.md.

A route grows one point at a time (:func:`extend`), fed a :class:`Stop` (the point's legs and
windows, gathered once per tour); its penalised cost is read off when it is closed
(:func:`route_cost`). The same step serves the two splits and the NNC construction.

- ``wait``: take off to reach the first point as its window opens, start at
  ``max(arrival, s)``; penalty, violations and their size accumulate along the route.
- ``no_wait`` and ``flexible`` choose times among candidate shifts (:mod:`jaxga.ga.windows`),
  evaluated beside the route by its scan. A ``flexible`` route that fits no tolerance
  schedule falls back to the ``wait`` schedule.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from .instance import Instance, airborne_of, depot_of, flight_time, origin_of, ready_of
from .windows import TIME_TOL, Candidates, last_shift, outside, window_penalty

# float32 slack of the battery (and the capacity), a fraction of it.
BATTERY_TOL = 1e-6


class Stop(NamedTuple):
    """What a route needs to know of one point, as reached from the previous point of a tour
    (``leg``, ``leg_metres``) or straight from the depot (``takeoff``, ``takeoff_metres``). Shapes () or (n,)."""

    leg: jax.Array       # seconds of flight from the previous point
    leg_metres: jax.Array      # metres from the previous point
    takeoff: jax.Array   # seconds of flight from the UAV's origin (its centre)
    takeoff_metres: jax.Array  # metres from the UAV's origin
    home: jax.Array      # metres back to the depot
    window_start: jax.Array
    window_end: jax.Array
    tolerance_start: jax.Array
    tolerance_end: jax.Array
    service: jax.Array
    load: jax.Array      # what the visit loads onto the UAV
    barred: jax.Array | None = None  # bool: the UAV may not serve the point (None: any may)


def stops_along(tour, inst: Instance) -> Stop:
    """The stops of a tour (n,) of points 0..n-1, in tour order, each reached from its
    predecessor in the tour."""
    nodes = tour + 1
    previous = jnp.concatenate([jnp.zeros(1, nodes.dtype), nodes[:-1]])
    return stops_from(previous, nodes, inst)


def stops_from(previous, nodes, inst: Instance) -> Stop:
    """Stops for ``nodes`` reached from ``previous`` nodes (broadcasting); the depot is the
    instance's centre (:func:`jaxga.ga.instance.at_row`), node 0 where it has none, and a
    route takes off from its UAV's origin (:func:`jaxga.ga.instance.origin_of`)."""
    depot, origin, d = depot_of(inst), origin_of(inst), inst.distances
    return Stop(
        leg=flight_time(inst, previous, nodes), leg_metres=d[previous, nodes],
        takeoff=flight_time(inst, origin, nodes), takeoff_metres=d[origin, nodes],
        home=d[nodes, depot],
        window_start=inst.window_start[nodes], window_end=inst.window_end[nodes],
        tolerance_start=inst.tolerance_start[nodes], tolerance_end=inst.tolerance_end[nodes],
        service=inst.service[nodes], load=inst.load[nodes],
        barred=None if inst.barred is None else inst.barred[nodes],
    )


def no_wait_offsets(stops: Stop):
    """``offset_k``: the no-wait arrival at each tour position after a take-off at 0 from
    position 0, seconds, shape (n,)."""
    legs = stops.service[:-1] + stops.leg[1:]
    return stops.takeoff[0] + jnp.concatenate([jnp.zeros(1, legs.dtype), jnp.cumsum(legs)])


class RouteState(NamedTuple):
    """A route under construction (all fields shape ())."""

    size: jax.Array     # int32 number of points
    home: jax.Array     # metres from the last point back to the depot
    dist: jax.Array     # metres flown so far, return leg excluded
    service: jax.Array  # seconds of inspection
    load: jax.Array     # load carried, units of params.capacity
    wait: jax.Array     # seconds hovered before starts (wait schedule)
    clock: jax.Array    # end of the last inspection under the wait schedule, seconds
    offset: jax.Array   # end of the last inspection without any waiting, after take-off
    penalty: jax.Array  # yuan of window penalties (wait schedule)
    count: jax.Array    # starts outside their tolerance window (wait schedule)
    excess: jax.Array   # seconds outside tolerance of those starts (wait schedule)
    earliest_shift: jax.Array  # least take-off keeping every start >= S (and take-off >= ready)
    latest_takeoff: jax.Array  # latest take-off keeping every start <= E (no_wait)
    fits_tolerance: jax.Array  # bool: some flexible schedule keeps every start in tolerance
    barred: jax.Array   # points its UAV may not serve (float32; 0 where every UAV may)
    takeoff: jax.Array  # when it leaves its origin under the wait schedule, seconds


def empty_route() -> RouteState:
    """A route with no point yet."""
    zero = jnp.zeros((), jnp.float32)
    return RouteState(jnp.zeros((), jnp.int32), zero, zero, zero, zero, zero, zero, zero, zero,
                      zero, zero, zero, jnp.full((), jnp.inf, jnp.float32), jnp.ones((), bool),
                      zero, zero)


def extend(route: RouteState, stop: Stop, inst: Instance) -> RouteState:
    """Append the point of ``stop`` to ``route`` (every policy's bookkeeping at once; each
    policy reads the fields it needs, and XLA drops the rest)."""
    first = route.size == 0
    leg = jnp.where(first, stop.takeoff, stop.leg)
    offset = jnp.where(first, leg, route.offset + leg)
    depart = jnp.maximum(stop.window_start - leg, ready_of(inst))
    arrival = jnp.where(first, depart + leg, route.clock + leg)
    start = jnp.maximum(arrival, stop.window_start)
    raw, flag = outside(start, stop)
    if inst.warp is not None:  # only a counted violation warps, so feasibility agrees
        start = jnp.where(inst.warp & flag, jnp.minimum(start, stop.tolerance_end), start)
    earliest = jnp.maximum(jnp.where(first, ready_of(inst), route.earliest_shift),
                           stop.tolerance_start - offset)
    return RouteState(
        size=route.size + 1, home=stop.home,
        dist=route.dist + jnp.where(first, stop.takeoff_metres, stop.leg_metres),
        service=route.service + stop.service, load=route.load + stop.load,
        wait=route.wait + jnp.maximum(start - arrival, 0.0), clock=start + stop.service,
        offset=offset + stop.service,
        penalty=route.penalty + window_penalty(start, stop, inst),
        count=route.count + flag, excess=route.excess + jnp.where(flag, raw, 0.0),
        earliest_shift=earliest,
        latest_takeoff=jnp.minimum(route.latest_takeoff, stop.tolerance_end - offset),
        fits_tolerance=route.fits_tolerance & (earliest <= stop.tolerance_end - offset + TIME_TOL),
        barred=route.barred if stop.barred is None else route.barred + stop.barred,
        takeoff=jnp.where(first, depart, route.takeoff),
    )


def battery(route: RouteState, wait, inst: Instance):
    """Fraction of a battery the closed route uses (return leg included), hovering ``wait``
    seconds besides its inspections."""
    p = inst.params
    # Products with reciprocals, never divisions by a run's numbers: see docs/reliability.md.
    flight = (route.dist + route.home) * (1.0 / p.speed)
    used = flight * (1.0 / p.cruise_limit) + (route.service + wait) * (1.0 / p.hover_limit)
    return used if inst.launch is None else inst.launch.used + used


class WindowTerms(NamedTuple):
    """What a closed route's chosen schedule gives its window terms (shape () each)."""

    penalty: jax.Array     # yuan of window penalties
    violations: jax.Array  # starts outside their tolerance window
    excess: jax.Array      # seconds outside tolerance of those starts
    waited: jax.Array      # seconds hovered waiting before starts (and, in flight, before
    #                        flying on)


def window_terms(route: RouteState, scan, cands: Candidates | None, inst: Instance,
                 policy: str) -> WindowTerms:
    """The window terms of the closed route's chosen schedule under ``policy``. A UAV in
    flight also hovers from its ready time until it takes off: the take-off's shift past
    the scan's ``takeoff`` (or, under ``wait``, its take-off past its ready time)."""
    in_air = lambda seconds: jnp.where(airborne_of(inst), seconds, 0.0)  # noqa: E731
    waited_wait = route.wait + in_air(route.takeoff - ready_of(inst))
    if policy == "wait":
        return WindowTerms(route.penalty, route.count, route.excess, waited_wait)
    if policy == "no_wait":
        least = scan.excess <= scan.excess.min() + TIME_TOL
        penalty = jnp.where(least, scan.penalty, jnp.inf)
        cheapest = least & (penalty <= penalty.min() * (1 + 1e-6) + 1e-5)
        k = jnp.argmin(jnp.where(cheapest, cands.shift, jnp.inf))
        return WindowTerms(scan.penalty[k], scan.count[k], scan.flagged[k],
                           in_air(cands.shift[k] - scan.takeoff))
    optimum, last = last_shift(scan)
    # The first start at min(earliest, last) (see last_shift); the UAV hovers for the difference.
    first = jnp.minimum(scan.earliest, last)
    waited = last - first + in_air(first - scan.takeoff)
    pick = lambda a, b: jnp.where(route.fits_tolerance, a, b)  # noqa: E731
    zero = jnp.zeros((), jnp.float32)
    return WindowTerms(pick(optimum, route.penalty), pick(zero, route.count),
                       pick(zero, route.excess), pick(waited, waited_wait))


def overload(route: RouteState, inst: Instance):
    """How far the route's load exceeds the capacity, as a fraction of it (0 within it, with
    the battery's slack)."""
    over = route.load * (1.0 / inst.params.capacity) - 1.0
    return jnp.where(over > BATTERY_TOL, over, 0.0)


def is_feasible(route: RouteState, scan, cands, inst: Instance, policy: str):
    """Whether the closed route breaks no constraint. Without a scan, a ``flexible`` route's
    battery is judged by its wait schedule."""
    if policy == "wait":
        windows_ok = route.count == 0
    elif policy == "no_wait":
        windows_ok = route.earliest_shift <= route.latest_takeoff + TIME_TOL
    else:
        windows_ok = route.fits_tolerance
    wait = route.wait if scan is None else window_terms(route, scan, cands, inst, policy).waited
    return (windows_ok & (battery(route, wait, inst) <= 1.0 + BATTERY_TOL)
            & (overload(route, inst) == 0.0) & (route.barred == 0))


def route_cost(route: RouteState, scan, cands, inst: Instance, policy: str):
    """Penalised cost of the closed route (C_e + C_d d + C_h A + penalties + infeasibility;
    each point its UAV may not serve is a violation, as the oracle's ``type``)."""
    p = inst.params
    penalty, count, excess, wait = window_terms(route, scan, cands, inst, policy)
    use = battery(route, wait, inst)
    over = use > 1.0 + BATTERY_TOL
    overloaded = overload(route, inst)
    cost = (p.fixed + p.flight_per_m * (route.dist + route.home) + p.hover_per_s * route.service
            + penalty)
    size = excess * (1.0 / inst.horizon) + jnp.where(over, use - 1.0, 0.0) + overloaded
    # each point the UAV may not serve: a violation of size 1, as the oracle's ``type``
    return cost + inst.weight * (count + over + (overloaded > 0) + size + 2.0 * route.barred)


def idle_cost(inst: Instance):
    """Penalised cost of a row with no point, yuan: 0, or for a UAV in flight its flight home
    from where it is (and the battery's violation if even that is beyond it)."""
    if inst.launch is None:
        return jnp.zeros((), jnp.float32)
    p, launch = inst.params, inst.launch
    home = inst.distances[launch.origin, depot_of(inst)]
    use = launch.used + home * (1.0 / p.speed) * (1.0 / p.cruise_limit)
    over = use > 1.0 + BATTERY_TOL
    cost = p.flight_per_m * home + inst.weight * (over + jnp.where(over, use - 1.0, 0.0))
    return jnp.where(launch.airborne, cost, 0.0)


def fleet_penalty(routes, inst: Instance):
    """Infeasibility penalty of using ``routes`` UAVs when the fleet has ``T``."""
    excess = routes - inst.params.fleet
    return jnp.where(excess > 0, inst.weight * (1.0 + excess), 0.0)
