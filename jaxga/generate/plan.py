"""The generated scenario's known feasible plan, and the windows built around it.

The points are split into routes by an angular sweep around the depot (random route sizes, cut
shorter where the battery needs it); each route is ordered by nearest neighbour on the
shortest-path distances and flown as a no-wait schedule: take off at a random ``t0`` and start
every inspection on arrival ``a``. Each agreed window ``[s, e]`` is placed around ``a`` with
random slack of at least a second (whole seconds, ``s < a < e``), and the tolerance window around
the agreed one (equal to it for a share of hard points). Why the plan is then feasible under
every policy is told in :mod:`jaxga.generate`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import ParameterError
from .options import Options


def _sweep_order(depot: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Point indices (0-based) by angle around the depot in the x-y plane, starting after the
    widest empty angle, so that no group of neighbours is split by where the sweep starts."""
    angles = np.arctan2(positions[:, 1] - depot[1], positions[:, 0] - depot[0])
    order = np.argsort(angles, kind="stable")
    gaps = np.diff(np.concatenate([angles[order], angles[order[:1]] + 2 * np.pi]))
    return np.roll(order, -(int(np.argmax(gaps)) + 1))


def _nearest_neighbour(points: Sequence[int], distances: np.ndarray) -> list[int]:
    """``points`` (matrix indices, 1..n) in nearest-neighbour order from the depot;
    ``distances`` (n + 1, n + 1) metres."""
    left, route, here = list(points), [], 0
    while left:
        here = left.pop(int(np.argmin(distances[here, left])))
        route.append(here)
    return route


def _battery_bound(route: Sequence[int], distances: np.ndarray, service: np.ndarray,
                   opts: Options, max_wait: float) -> float:
    """The route's battery fraction with ``max_wait`` seconds of hover waiting added: an upper
    bound under every policy (``service`` (n,) seconds, ``distances`` (n + 1, n + 1) metres)."""
    stops = [0, *route, 0]
    flight_s = distances[stops[:-1], stops[1:]].sum() / opts.speed
    hover_s = service[np.asarray(route) - 1].sum() + max_wait
    return flight_s / opts.cruise_limit + hover_s / opts.hover_limit


def sweep_routes(rng: np.random.Generator, nodes: np.ndarray, distances: np.ndarray,
                 service: np.ndarray, opts: Options, max_wait: float) -> list[list[int]]:
    """The known plan's routes (matrix indices 1..n): consecutive groups of the angular sweep,
    of random size, each cut shorter until the battery holds, in nearest-neighbour order.

    Args:
        nodes: (n + 1, 3) metres, the depot first.
        distances: (n + 1, n + 1) metres.
        service: (n,) seconds.
        opts: the route sizes (``route_size``), the speed and the battery.
        max_wait: seconds of hover waiting the battery must allow on each route.

    Raises:
        ParameterError: a point too far for one battery charge even alone.
    """
    rest = list(_sweep_order(nodes[0], nodes[1:]) + 1)
    routes = []
    while rest:
        size = min(len(rest), int(rng.integers(opts.route_size[0], opts.route_size[1] + 1)))
        route = _nearest_neighbour(rest[:size], distances)
        while _battery_bound(route, distances, service, opts, max_wait) > 1.0:
            if size == 1:
                raise ParameterError(f"generate: point {route[0]} is out of one battery's reach "
                                     "(raise cruise_limit or hover_limit)")
            size -= 1
            route = _nearest_neighbour(rest[:size], distances)
        routes.append(route)
        rest = rest[size:]
    return routes


def planned_arrivals(route: Sequence[int], takeoff: float, distances: np.ndarray,
                     service: np.ndarray, speed: float) -> np.ndarray:
    """Arrival times (m,) seconds at a route's points when it takes off at ``takeoff`` seconds
    and starts every inspection on arrival (``speed`` m/s)."""
    stops = [0, *route]
    travel = distances[stops[:-1], stops[1:]] / speed
    served = np.concatenate([[0.0], np.cumsum(service[np.asarray(route) - 1])[:-1]])
    return takeoff + np.cumsum(travel) + served


def windows_around(rng: np.random.Generator, arrivals: np.ndarray, opts: Options
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Agreed and tolerance windows, each (n, 2) whole seconds, around planned arrivals (n,)
    seconds: ``s <= a - early``, ``e >= a + late``, the tolerance ``tolerance`` seconds wider on
    each side (not at all for a ``hard_share`` of the points), nothing below 0."""
    n = len(arrivals)
    start = np.maximum(0.0, np.floor(arrivals - rng.uniform(*opts.early_slack, n)))
    end = np.ceil(arrivals + rng.uniform(*opts.late_slack, n))
    soft = rng.uniform(size=n) >= opts.hard_share
    margin = np.round(rng.uniform(*opts.tolerance, (2, n))) * soft
    windows = np.stack([start, end], axis=1)
    tolerances = np.stack([np.maximum(0.0, start - margin[0]), end + margin[1]], axis=1)
    return windows, tolerances
