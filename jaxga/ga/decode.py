"""Route splitting: a giant tour (a permutation of the points) into at most T routes (SPEC 4).

- ``optimal``: Prins' split. The penalised cost of every segment ``tour[i..j]`` as one route is
  tabulated (all starts at once, one point per step), then a shortest path over the tour's
  prefixes, layered by the number of routes, picks the cheapest partition. Layers run up to
  the static ``max_routes``; partitions with more routes than the run's fleet size T pay the
  fleet penalty, so the split is exact for every T <= max_routes.
- ``greedy``: append points to the current route while it stays feasible, else open a new
  route; routes beyond T are a fleet violation.

Both return the penalised cost (the GA's fitness; see :mod:`jaxga.penalty`) and a mask of
the tour positions where routes start.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from .instance import Instance
from .routes import accumulate, candidates, empty_route, extend, fleet_penalty, is_feasible, route_cost

SPLITS = ("optimal", "greedy")


class Decoded(NamedTuple):
    """A decoded tour."""

    cost: jax.Array    # () penalised cost, yuan
    starts: jax.Array  # (n,) bool: a route starts at this tour position


def arrival_offsets(tour_nodes, inst: Instance):
    """Seconds after take-off at which each tour position would be reached by a route that
    starts at position 0 and runs over the whole tour without waiting, shape (n,).

    The offsets of a route starting at position q are ``offsets - offsets[q] + t_0,tour[q]``.
    """
    legs = inst.travel[tour_nodes[:-1], tour_nodes[1:]] + inst.service[tour_nodes[:-1]]
    return jnp.concatenate([jnp.zeros((1,), jnp.float32), jnp.cumsum(legs)])


def _candidates_for(start, tour_nodes, offsets, inst: Instance, policy: str):
    """The empty scan of a route starting at tour position ``start`` (None under wait)."""
    relative = offsets - offsets[start] + inst.travel[0, tour_nodes[start]]
    return candidates(relative, tour_nodes, inst, policy)


def segment_costs(tour, inst: Instance, policy: str):
    """Penalised cost of each segment as one route.

    Args:
        tour: (n,) int permutation of the points 0..n-1.

    Returns:
        (n, n) float: entry ``[i, L]`` is the cost of the route over tour positions
        ``i .. i + L``; ``inf`` where ``i + L >= n``.
    """
    n = tour.shape[0]
    nodes = tour + 1
    offsets = arrival_offsets(nodes, inst)
    starts = jnp.arange(n)
    routes = jax.vmap(lambda _: empty_route())(starts)
    scans = jax.vmap(lambda q: _candidates_for(q, nodes, offsets, inst, policy))(starts)

    def step(carry, length):
        routes, scans = carry
        position = jnp.minimum(starts + length, n - 1)
        node = nodes[position]
        routes, arrival = jax.vmap(lambda r, v: extend(r, v, inst, policy))(routes, node)
        if scans is not None:
            scans = jax.vmap(lambda s, a, v, q: accumulate(s, a, v, q, inst))(
                scans, arrival, node, position)
        cost = jax.vmap(lambda r, s: route_cost(r, s, inst, policy))(routes, scans)
        return (routes, scans), jnp.where(starts + length < n, cost, jnp.inf)

    _, costs = jax.lax.scan(step, (routes, scans), jnp.arange(n))
    return costs.T


def split_optimal(tour, inst: Instance, policy: str, max_routes: int) -> Decoded:
    """Prins' split with at most ``max_routes`` routes (exact; see the module docstring)."""
    n = tour.shape[0]
    table = segment_costs(tour, inst, policy)
    # arc[p, q]: cost of one route over tour positions p .. q-1 (prefix lengths p < q).
    p, q = jnp.meshgrid(jnp.arange(n + 1), jnp.arange(n + 1), indexing="ij")
    arc = jnp.where(q > p, table[jnp.minimum(p, n - 1), jnp.clip(q - 1 - p, 0, n - 1)], jnp.inf)

    def layer(best, _):
        through = best[:, None] + arc
        return through.min(axis=0), (through.min(axis=0), through.argmin(axis=0))

    first = jnp.full((n + 1,), jnp.inf, jnp.float32).at[0].set(0.0)
    _, (best, pred) = jax.lax.scan(layer, first, None, length=max_routes)
    routes = jnp.arange(1, max_routes + 1)
    totals = best[:, n] + fleet_penalty(routes, inst)
    used = jnp.argmin(totals)

    def back(k, carry):
        end, starts = carry
        layer_k = used - k
        active = layer_k >= 0
        begin = pred[jnp.maximum(layer_k, 0), end]
        starts = jnp.where(active, starts.at[jnp.minimum(begin, n - 1)].set(True), starts)
        return jnp.where(active, begin, end), starts

    _, starts = jax.lax.fori_loop(0, max_routes, back, (jnp.asarray(n), jnp.zeros(n, bool)))
    return Decoded(totals[used], starts)


def split_greedy(tour, inst: Instance, policy: str) -> Decoded:
    """Greedy split: one pass, a new route whenever the next point would break the current one."""
    n = tour.shape[0]
    nodes = tour + 1
    offsets = arrival_offsets(nodes, inst)

    def opened(position):
        route, arrival = extend(empty_route(), nodes[position], inst, policy)
        scan = _candidates_for(position, nodes, offsets, inst, policy)
        return route, accumulate(scan, arrival, nodes[position], position, inst)

    def step(carry, position):
        route, scan, total, count = carry
        grown, arrival = extend(route, nodes[position], inst, policy)
        grown_scan = accumulate(scan, arrival, nodes[position], position, inst)
        keep = is_feasible(grown, grown_scan, inst, policy)
        fresh, fresh_scan = opened(position)
        closed = route_cost(route, scan, inst, policy)
        pick = lambda a, b: jax.tree.map(lambda x, y: jnp.where(keep, x, y), a, b)  # noqa: E731
        return (pick(grown, fresh), pick(grown_scan, fresh_scan),
                total + jnp.where(keep, 0.0, closed), count + jnp.where(keep, 0, 1)), ~keep

    route, scan = opened(0)
    init = (route, scan, jnp.zeros((), jnp.float32), jnp.ones((), jnp.int32))
    (route, scan, total, count), new_route = jax.lax.scan(step, init, jnp.arange(1, n))
    total = total + route_cost(route, scan, inst, policy) + fleet_penalty(count, inst)
    return Decoded(total, jnp.concatenate([jnp.ones(1, bool), new_route]))


def decode(tour, inst: Instance, *, split: str, policy: str, max_routes: int) -> Decoded:
    """Split ``tour`` (n,) by ``split`` under ``policy``; see the module docstring."""
    if split == "optimal":
        return split_optimal(tour, inst, policy, max_routes)
    if split == "greedy":
        return split_greedy(tour, inst, policy)
    raise ValueError(f"split: must be one of {SPLITS} (got {split!r})")


def routes_of(tour, starts) -> list[list[int]]:
    """The routes of a decoded tour as lists of node indices (1..n), in NumPy."""
    import numpy as np

    tour, starts = np.asarray(tour), np.asarray(starts)
    cuts = np.flatnonzero(starts)
    return [list(map(int, part + 1)) for part in np.split(tour, cuts[1:]) if len(part)]
