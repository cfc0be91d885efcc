"""The exact penalised cost of one padded route, and of a whole solution, in JAX.

The route is timed by the point-by-point primitives of :mod:`jaxga.ga.routes`, so its cost is
the value the splits give (docs/model.md, "Timing of a route"). Under ``no_wait`` and
``flexible`` the candidate shifts are the route's own: ``bound - offset_k`` for the four
window bounds of each of its points and the take-off at its UAV's earliest (shift 0 on the
ground at the day's start), which is the oracle's
candidate set for one route, so the schedule is exact with 4 L + 1 candidates instead of the
tour's 5 n.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..ga import routes as timing, windows
from ..ga.instance import Instance, airborne_of, at_row, ready_of
from ..ga.loops import varying
from .routes import lengths


def route_stops(route: jax.Array, inst: Instance) -> timing.Stop:
    """The stops of a padded route (L,) of node indices, each reached from its predecessor
    (the depot for the first); fields shape (L,)."""
    previous = jnp.concatenate([jnp.zeros(1, route.dtype), route[:-1]])
    return timing.stops_from(previous, route, inst)


def route_candidates(stops: timing.Stop, offsets: jax.Array, size: jax.Array, ready
                     ) -> windows.Candidates:
    """The route's own candidate shifts, shape (4 L + 1,): the four window bounds of each
    point and the take-off at ``ready`` (seconds, its UAV's earliest).

    The candidates of empty slots (position >= ``size``) become copies of the take-off
    candidate: a duplicate of a candidate changes neither schedule (ties go to the earliest
    copy), so no mask is needed further on.
    """
    slots = offsets.shape[0]
    bounds = jnp.stack([stops.tolerance_start, stops.window_start, stops.window_end,
                        stops.tolerance_end])
    owner = jnp.tile(jnp.arange(slots, dtype=jnp.int32), 4)
    real = owner < size
    takeoff = jnp.full((1,), ready, offsets.dtype)
    shift = jnp.concatenate([jnp.where(real, (bounds - offsets).ravel(), takeoff), takeoff])
    bound = jnp.concatenate([jnp.where(real, bounds.ravel(), 0.0), jnp.zeros(1, offsets.dtype)])
    owner = jnp.concatenate([jnp.where(real, owner, -1), jnp.full(1, -1, jnp.int32)])
    return windows.Candidates(shift, owner, bound)


class _Timed(NamedTuple):
    """A padded route timed slot by slot (:func:`_timed`)."""

    state: timing.RouteState
    scan: object                  # the policy's scan (None under ``wait``)
    cands: windows.Candidates | None
    offsets: jax.Array | None     # (L,) no-wait arrivals (None under ``wait``)
    wait_start: jax.Array         # (L,) each point's start in the wait schedule
    own_shift: jax.Array | None   # (L,) flexible: each point's earliest best shift (inf: empty)


def _timed(route: jax.Array, inst: Instance, policy: str) -> _Timed:
    """The point-by-point timing of a padded route (L,), every slot in one scan."""
    stops = route_stops(route, inst)
    active = route > 0
    size = active.sum()
    positions = jnp.arange(route.shape[0], dtype=jnp.int32)
    if policy == "wait":
        offsets = cands = scan = None
    else:
        offsets = timing.no_wait_offsets(stops)
        cands = route_candidates(stops, offsets, size, ready_of(inst))
        scan = windows.open_scan(cands, jnp.asarray(ready_of(inst), jnp.float32), policy,
                                airborne_of(inst))

    def step(carry, x):
        state, scan = carry
        stop, on, position = x[0], x[1], x[2]
        grown = timing.extend(state, stop, inst)
        state = jax.tree.map(lambda a, b: jnp.where(on, a, b), grown, state)
        own = jnp.full((), jnp.inf, jnp.float32)
        if scan is not None:
            point = windows.at_candidates(cands, stop, x[3], position, inst)
            if policy == "flexible":
                grown_scan, own = windows.accumulate_start(scan, point, cands)
            else:
                grown_scan = windows.accumulate(scan, point, cands)
            scan = jax.tree.map(lambda a, b: jnp.where(on, a, b), grown_scan, scan)
        return (state, scan), (grown.clock - stop.service, jnp.where(on, own, jnp.inf))

    xs = (stops, active, positions) + (() if scan is None else (offsets,))
    (state, scan), (wait_start, own) = jax.lax.scan(
        step, varying((timing.empty_route(), scan), route), xs)
    return _Timed(state, scan, cands, offsets, wait_start,
                  own if policy == "flexible" else None)


def route_cost(route: jax.Array, inst: Instance, policy: str) -> jax.Array:
    """Penalised cost of one padded route, yuan (for an empty route 0, or a UAV in flight's
    flight home, :func:`jaxga.ga.routes.idle_cost`).

    Args:
        route: (L,) int32 node indices 1..n, left-aligned, 0 in empty slots.
        inst: the run's instance.
        policy: ``wait``, ``no_wait`` or ``flexible`` (static).

    Returns:
        () float32: fixed + flight + hover + window penalties + infeasibility terms, as
        :func:`jaxga.ga.routes.route_cost` gives for the same route.
    """
    return route_cost_and_penalty(route, inst, policy)[0]


def route_cost_and_penalty(route: jax.Array, inst: Instance,
                           policy: str) -> tuple[jax.Array, jax.Array]:
    """(:func:`route_cost`, the window penalties of formula 5 in it, yuan, 0 for an empty
    route), both () float32."""
    t = _timed(route, inst, policy)
    cost = timing.route_cost(t.state, t.scan, t.cands, inst, policy)
    penalty = timing.window_terms(t.state, t.scan, t.cands, inst, policy).penalty
    empty = t.state.size == 0
    return jnp.where(empty, timing.idle_cost(inst), cost), jnp.where(empty, 0.0, penalty)


def flexible_starts(route: jax.Array, inst: Instance) -> jax.Array:
    """(L,) each point's start in the route's ``flexible`` schedule, seconds: the earliest
    optimal one (:func:`jaxga.ga.windows.last_shift`), or the wait schedule where no schedule
    keeps every start within tolerance (as the route's cost takes it); any value in empty
    slots."""
    t = _timed(route, inst, "flexible")
    _, last = windows.last_shift(t.scan)
    shifts = jnp.minimum(jax.lax.cummin(t.own_shift, reverse=True), last)
    return jnp.where(t.state.fits_tolerance, t.offsets + shifts, t.wait_start)


def route_costs(routes: jax.Array, inst: Instance, policy: str) -> jax.Array:
    """(R,) penalised cost of each route of a solution (R, L), each flown by its row's UAV
    (:func:`jaxga.ga.instance.at_row`)."""
    return route_costs_and_penalties(routes, inst, policy)[0]


def route_costs_and_penalties(routes: jax.Array, inst: Instance,
                              policy: str) -> tuple[jax.Array, jax.Array]:
    """(:func:`route_costs`, (R,) the window penalties in each, yuan), as
    :func:`route_cost_and_penalty` gives them route by route."""
    rows = jnp.arange(routes.shape[0])
    return jax.vmap(lambda r, k: route_cost_and_penalty(r, at_row(inst, k), policy))(
        routes, rows)


def ordered_sum(values: jax.Array) -> jax.Array:
    """The sum of ``values`` (R,) added in index order. XLA's CPU reductions may add in an
    order that depends on the shape of the whole batch (a sum over a solution's routes gave
    other last bits in a batch of 80 runs than alone); a chain of adds keeps one order."""
    return functools.reduce(jnp.add, [values[k] for k in range(values.shape[0])])


def total_cost(costs: jax.Array, routes: jax.Array, inst: Instance) -> jax.Array:
    """Penalised cost of a solution (R, L) from its route costs (R,): their sum
    (:func:`ordered_sum`) plus the fleet penalty of its non-empty routes."""
    return ordered_sum(costs) + timing.fleet_penalty((lengths(routes) > 0).sum(), inst)


def solution_cost(routes: jax.Array, inst: Instance, policy: str) -> jax.Array:
    """() penalised cost of a solution (R, L), as the oracle's ``penalised_cost``."""
    return total_cost(route_costs(routes, inst, policy), routes, inst)
