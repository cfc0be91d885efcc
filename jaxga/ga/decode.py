"""Route splitting: a giant tour (a permutation of the points) into at most T routes (docs/algorithm.md).

- ``optimal``: Prins' split, a shortest path over the tour's prefixes layered by the number of
  routes. One scan runs over the tour's end position ``j``: every route start ``i <= j``
  appends point ``j`` at once (the same point for all, so no per-start gathers), which gives
  the cost of every segment ``i..j`` as one route, and the layers of the shortest path
  advance in the same step. Layers run up to the static ``max_routes``; only partitions into
  at most the run's fleet size T routes are candidates (the minimum-cost partition under the fleet limit), so
  the split is exact for every T <= max_routes and never exceeds the fleet. Optionally only
  the last ``max_points`` starts are kept (routes of bounded length, O(n max_points)); should
  no partition into T routes of that length exist, more routes pay the fleet penalty.
- ``greedy``: append points to the current route while it stays feasible, else open a new
  route; routes beyond T are a fleet violation.

Both return the penalised cost (the GA's fitness; see :mod:`jaxga.penalty`) and a mask of
the tour positions where routes start.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ..params import SPLITS
from .instance import Instance, airborne_of, at_row, ready_of
from .loops import varying
from .routes import (
    empty_route, extend, fleet_penalty, is_feasible, no_wait_offsets, route_cost, stops_along,
)
from .windows import accumulate, at_candidates, candidates, open_scan


class Decoded(NamedTuple):
    """A decoded tour."""

    cost: jax.Array    # () penalised cost, yuan
    starts: jax.Array  # (n,) bool: a route starts at this tour position


def _take(tree, j):
    return jax.tree.map(lambda x: x[j], tree)


def _where(mask, a, b):
    """``a`` where ``mask`` (leading axes of every leaf), else ``b``."""
    def pick(x, y):
        return jnp.where(mask.reshape(mask.shape + (1,) * (x.ndim - mask.ndim)), x, y)
    return jax.tree.map(pick, a, b)


def split_optimal(tour, inst: Instance, policy: str, max_routes: int, *,
                  with_routes: bool = True, max_points: int | None = None) -> Decoded:
    """Prins' split with at most ``max_routes`` routes (exact; see the module docstring).

    ``max_points`` bounds the points per route (default: n, no bound): only the last
    ``max_points`` positions can start the route that ends at a position, so the work per
    tour is O(n max_points) instead of O(n^2). With a bound no feasible route can exceed
    (:func:`jaxga.diagnose.route_points_bound`: battery, windows and capacity), the split stays exact
    over every partition of feasible routes.

    ``with_routes=False`` skips the bookkeeping of the route starts (the GA's fitness needs
    the cost only); ``starts`` is then all False.
    """
    n = tour.shape[0]
    width = n if max_points is None else min(max_points, n)
    slots = jnp.arange(width)
    kinds = None if inst.vehicles is None else inst.vehicles.kinds

    def timing(kind):
        """The tour's stops, no-wait offsets and candidate shifts as UAV ``kind`` flies it
        (None: the instance's one UAV type)."""
        at = inst if kind is None else at_row(inst, kind)
        stops = stops_along(tour, at)
        offsets = no_wait_offsets(stops)
        return stops, offsets, candidates(stops, offsets, policy, ready_of(at))

    def opened(cands):
        """Every slot's empty route and scan."""
        return (jax.vmap(lambda _: empty_route())(slots),
                None if cands is None else jax.vmap(lambda _: open_scan(cands, jnp.inf,
                                                                        policy))(slots))

    def grown(routes, scans, fresh, active, j, kind, timed):
        """Slot by slot, the routes and scans with point ``j`` appended (the fresh slot's
        route starting at ``j``), and the cost of each as one route flown by ``kind``
        (``timed``: its :func:`timing`)."""
        at = inst if kind is None else at_row(inst, kind)
        stops, offsets, cands = timed
        routes = _where(fresh, jax.vmap(lambda _: empty_route())(slots), routes)
        stop = _take(stops, j)
        routes = _where(active, jax.vmap(lambda r: extend(r, stop, at))(routes), routes)
        if scans is not None:
            # the take-off candidate itself: recomputed, the shift may round apart from it
            start = open_scan(cands, cands.shift[4 * n + j], policy, airborne_of(at))
            scans = _where(fresh, jax.vmap(lambda _: start)(slots), scans)
            point = at_candidates(cands, stop, offsets[j], j, at)
            scans = _where(active, jax.vmap(lambda s: accumulate(s, point, cands))(scans),
                           scans)
        cost = jax.vmap(lambda r, s: route_cost(r, s, cands, at, policy))(routes, scans)
        return routes, scans, cost

    # Slot j % width holds the route that starts at position j; its origin is that start
    # (negative: none yet). The origins depend on j and the slot alone, so they stay outside
    # the loop's carry: batched with the tours, their gathers into ``best`` would be per-tour
    # gathers, a large share of a wait split's time.
    # With several kinds of UAV (centre and type), every slot's route is kept as each kind
    # flies it, and a segment costs what its cheapest kind pays (the kinds' counts aside:
    # the education gives each route its UAV).
    timed = timing(None) if kinds is None else jax.vmap(timing)(kinds)
    routes, scans = opened(timed[2]) if kinds is None else jax.vmap(lambda t: opened(t[2]))(timed)
    # best[k, q]: least cost of covering the first q points with exactly k routes.
    best = jnp.full((max_routes + 1, n + 1), jnp.inf, jnp.float32).at[0, 0].set(0.0)
    pred = jnp.zeros((max_routes + 1, n + 1), jnp.int32)

    def step(carry, j):
        routes, scans, best, pred = carry
        fresh = slots == j % width
        origin = j - (j - slots) % width
        active = origin >= 0
        if kinds is None:
            routes, scans, cost = grown(routes, scans, fresh, active, j, None, timed)
        else:
            routes, scans, cost = jax.vmap(
                lambda r, s, k, t: grown(r, s, fresh, active, j, k, t))(routes, scans, kinds,
                                                                       timed)
            cost = cost.min(axis=0)
        before = best[:-1, jnp.maximum(origin, 0)]
        through = before + jnp.where(active, cost, jnp.inf)[None, :]
        least = through.min(axis=1)
        best = best.at[1:, j + 1].set(least)
        if with_routes:
            # Ties go to the earliest start, whatever slot it sits in.
            tied = jnp.where(active[None, :] & (through <= least[:, None]), origin[None, :], n)
            first = tied.min(axis=1)
            pred = pred.at[1:, j + 1].set(jnp.where(first < n, first, 0).astype(jnp.int32))
        return (routes, scans, best, pred), None

    init = varying((routes, scans, best, pred), tour)
    (_, _, best, pred), _ = jax.lax.scan(step, init, jnp.arange(n))
    # Under the fleet limit: partitions into more routes than the run's T are candidates only
    # when no partition into T or fewer exists (routes of at most max_points points), and then
    # they pay the fleet penalty.
    layers = jnp.arange(1, max_routes + 1)
    within = jnp.where(layers <= inst.params.fleet, best[1:, n], jnp.inf)
    totals = jnp.where(jnp.isfinite(within.min()), within,
                       best[1:, n] + fleet_penalty(layers, inst))
    used = jnp.argmin(totals)
    if not with_routes:
        return Decoded(totals[used], jnp.zeros(n, bool))

    def back(k, carry):
        end, marks = carry
        layer = used + 1 - k
        active = layer >= 1
        begin = pred[jnp.maximum(layer, 1), end]
        marks = jnp.where(active, marks.at[jnp.minimum(begin, n - 1)].set(True), marks)
        return jnp.where(active, begin, end), marks

    _, marks = jax.lax.fori_loop(0, max_routes, back, (jnp.asarray(n), jnp.zeros(n, bool)))
    return Decoded(totals[used], marks)


def split_greedy(tour, inst: Instance, policy: str) -> Decoded:
    """Greedy split: one pass, a new route whenever the next point would break the current one."""
    n = tour.shape[0]
    stops = stops_along(tour, inst)
    offsets = no_wait_offsets(stops)
    cands = candidates(stops, offsets, policy)

    def opened(j, stop, point):
        route = extend(empty_route(), stop, inst)
        scan = accumulate(open_scan(cands, stop.takeoff - offsets[j], policy), point, cands)
        return route, scan

    def evaluate(j):
        stop = _take(stops, j)
        return stop, None if cands is None else at_candidates(cands, stop, offsets[j], j, inst)

    def step(carry, j):
        route, scan, total, count = carry
        stop, point = evaluate(j)
        grown, grown_scan = extend(route, stop, inst), accumulate(scan, point, cands)
        keep = is_feasible(grown, grown_scan, cands, inst, policy)
        fresh, fresh_scan = opened(j, stop, point)
        closed = route_cost(route, scan, cands, inst, policy)
        return (_where(keep, grown, fresh), _where(keep, grown_scan, fresh_scan),
                total + jnp.where(keep, 0.0, closed), count + jnp.where(keep, 0, 1)), ~keep

    route, scan = opened(0, *evaluate(0))
    init = (route, scan, jnp.zeros((), jnp.float32), jnp.ones((), jnp.int32))
    init = varying(init, tour)
    (route, scan, total, count), new_route = jax.lax.scan(step, init, jnp.arange(1, n))
    total = total + route_cost(route, scan, cands, inst, policy) + fleet_penalty(count, inst)
    return Decoded(total, jnp.concatenate([jnp.ones(1, bool), new_route]))


def decode(tour, inst: Instance, *, split: str, policy: str, max_routes: int,
           with_routes: bool = True, max_points: int | None = None) -> Decoded:
    """Split ``tour`` (n,) by ``split`` under ``policy``; see the module docstring."""
    if split == "optimal":
        return split_optimal(tour, inst, policy, max_routes, with_routes=with_routes,
                             max_points=max_points)
    if split == "greedy":
        return split_greedy(tour, inst, policy)
    raise ValueError(f"split: must be one of {SPLITS} (got {split!r})")


# Bytes of split state a pass over a tile of tours may touch: about what a core's L2 cache
# holds. XLA's CPU backend runs each step of the split's loop as whole-array passes over
# every tour of the pass, so the state of a whole batch (MBs) streams through memory at
# every step; tiles of this size stay in cache (about 2x faster over a whole batch, results
# unchanged; benchmarks/profile_step.py).
TILE_BYTES = 1.5 * 2**20
TILE_TOURS = (8, 1024)


def tile_size(config, n: int, runs: int) -> int | None:
    """Tours of each run to decode per pass (``Config.decode_tile``) when ``runs`` runs
    share a device: the pass of ``runs x tile`` tours keeps its split state near
    :data:`TILE_BYTES` (a power of two within :data:`TILE_TOURS`). None: the population at once.

    Float32 words per tour: the stops (10 n), under ``no_wait`` and ``flexible`` the candidate
    shifts (C = 5 n, 8 words each), and per open route 13 words plus the scan over C (4 or 2
    words each); the optimal split keeps ``max_points`` routes and its (routes x n) tables.
    The greedy split under ``no_wait`` and ``flexible`` is not tiled: its one open route's
    scan is small next to the per-point work over the candidates, and tiles measured no
    faster there (up to 30 % slower).
    """
    if config.split == "greedy" and config.policy != "wait":
        return None
    candidates = 0 if config.policy == "wait" else 5 * n
    route = 13 + {"wait": 0, "no_wait": 4, "flexible": 2}[config.policy] * candidates
    words = 10 * n + 8 * candidates
    if config.split == "optimal":
        width = min(config.max_route_points or n, n)
        words += width * route + 2 * (config.max_routes + 1) * (n + 1)
    else:
        words += 2 * route
    tours = int(np.clip(TILE_BYTES // (4 * words), *TILE_TOURS))
    tours = 2 ** int(np.log2(tours))
    tile = max(1, tours // runs)
    return None if tile >= config.offspring else tile


def routes_of(tour, starts) -> list[list[int]]:
    """The routes of a decoded tour as lists of node indices (1..n), in NumPy."""
    tour, starts = np.asarray(tour), np.asarray(starts)
    cuts = np.flatnonzero(starts)
    return [list(map(int, part + 1)) for part in np.split(tour, cuts[1:]) if len(part)]
