"""What no plan can satisfy, found before any GA run: points no UAV can serve, and a lower
bound on the number of UAVs any feasible plan needs.

The checks hold under every timing policy: a point served by a UAV of its own starts at the
earliest when the UAV, taking off at 0, arrives (every policy may start it then or later, and
may wait on the ground for free), and hovers only for its inspection. Where a flight through
other points can be shorter than the direct leg (smooth paths, the metres of sharp turns, a
given matrix: the triangle inequality may fail), the checks read the shortest flight through
any nodes instead (:func:`shortest_flights`), so that they still hold.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from .params import Params

# Slack of the checks, as the evaluator's: seconds against window bounds, battery fraction.
TIME_TOL = 1e-6
BATTERY_TOL = 1e-9


@dataclasses.dataclass(frozen=True)
class Finding:
    """One thing no plan can satisfy. ``point`` is the point's id (None: the whole fleet)."""

    point: int | None
    reason: str

    def __str__(self) -> str:
        where = "fleet" if self.point is None else f"point {self.point}"
        return f"{where}: {self.reason}"


def shortest_flights(distances: np.ndarray) -> np.ndarray:
    """(m, m) metres: the shortest flight between every two nodes, directly or through any
    others (Floyd-Warshall over the matrix ``distances`` (m, m)), read-only. The matrix
    itself where it obeys the triangle inequality (shortest paths on the grid, straight
    lines), up to a rounding. Cached for the last two matrices (O(m^3): about 1 s for 1000
    points)."""
    d = np.ascontiguousarray(distances, dtype=np.float64)
    return _closure(d.shape, d.tobytes())


@functools.lru_cache(maxsize=2)
def _closure(shape: tuple[int, int], data: bytes) -> np.ndarray:
    d = np.frombuffer(data, dtype=np.float64).reshape(shape).copy()
    for k in range(shape[0]):
        np.minimum(d, d[:, k:k + 1] + d[k:k + 1, :], out=d)
    d.setflags(write=False)
    return d


def fleet_lower_bound(params: Params, distances: np.ndarray) -> int:
    """Fewest UAVs any feasible plan can use: the largest of five bounds.

    - Batteries: each UAV's holds ``flight / alpha + hover / delta <= 1``; summed over the
      fleet, the inspections hover ``sum(A_i)`` seconds and every point is flown into at least
      along its shortest leg in.
    - Windows: two points conflict when one UAV can serve neither after the other (starting
      the first as early as it may, the second's tolerance window has closed on arrival, by
      the shortest flights of :func:`shortest_flights`);
      points that conflict pairwise need a UAV each, so a clique of conflicts (found
      greedily) bounds the fleet.
    - Capacity: the loads summed, over one UAV's capacity.
    - Route length: no feasible route holds more than :func:`route_points_bound` points.
    - Workload: the points whose tolerance windows lie inside a span of time are inspected
      within it, with a flight of at least the shortest leg between two of them, so the
      span bounds how many UAVs share that work (:func:`_workload_bound`).

    Args:
        params: one run's parameters.
        distances: (n + 1, n + 1) metres, the depot first.
    """
    entry = _shortest_legs_in(distances)
    flight = entry.sum() / float(params.speed)
    load = flight / float(params.cruise_limit) + np.sum(params.service) / float(params.hover_limit)
    longest = route_points_bound(params, distances)
    carried = float(np.sum(params.load)) / float(params.capacity)
    return max(1, math.ceil(load - BATTERY_TOL), math.ceil(carried - BATTERY_TOL),
               len(_conflict_clique(params, distances)),
               math.ceil(len(entry) / longest), _workload_bound(params, distances))


def route_points_bound(params: Params, distances: np.ndarray) -> int:
    """Most points one feasible route can hold, the least of three bounds:

    - battery: m points hover at least their m shortest inspections and fly at least their m
      shortest legs in;
    - capacity: m points carry at least their m smallest loads;
    - windows: the inspections of a route follow one another, each after the previous one's
      inspection and a leg out of it, and all start inside their tolerance windows, so the
      m - 1 shortest (inspection + shortest leg out) of the points fit between the earliest
      window start and the latest window end.

    Args:
        params: one run's parameters. distances: (n + 1, n + 1) metres, the depot first.
    """
    speed = float(params.speed)
    entry = np.sort(_shortest_legs_in(distances)) / speed
    service = np.asarray(params.service, np.float64)
    load = (np.cumsum(entry) / float(params.cruise_limit)
            + np.cumsum(np.sort(service)) / float(params.hover_limit))
    battery = int(np.searchsorted(load, 1 + BATTERY_TOL, side="right"))
    legs = np.array(distances, dtype=np.float64)[1:, 1:]
    np.fill_diagonal(legs, np.inf)
    out = legs.min(axis=1) / speed if len(legs) > 1 else np.zeros(len(service))
    span = (float(np.max(params.tolerance_end)) - float(np.min(params.tolerance_start))
            + 2 * TIME_TOL)
    windows = 1 + int(np.searchsorted(np.cumsum(np.sort(service + out)), span, side="right"))
    carried = np.cumsum(np.sort(np.asarray(params.load, np.float64)))
    capacity = int(np.searchsorted(carried, float(params.capacity) * (1 + BATTERY_TOL),
                                   side="right"))
    return max(1, min(battery, windows, capacity))


def _shortest_legs_in(distances: np.ndarray) -> np.ndarray:
    """(n,) metres of the shortest leg into each point, from the depot or another point."""
    d = np.array(distances, dtype=np.float64)
    np.fill_diagonal(d, np.inf)
    return d[:, 1:].min(axis=0)


def _workload_bound(params: Params, distances: np.ndarray) -> int:
    """UAVs needed by the inspections that must lie inside a span of time.

    The points I whose inspections must start at or after ``a`` and end by ``b`` (tolerance
    windows, every policy) occupy a UAV that serves m of them for at least their inspections
    plus (m - 1) legs of at least ``l`` seconds, the shortest leg between two points; K UAVs
    then need ``sum_I A + (|I| - K) l <= K (b - a)``, so ``K >= (sum_I A + |I| l) / (b - a + l)``.
    Every ``a`` (a window start) and ``b`` (a window's latest end) is tried, O(n^2 log n).
    """
    speed = float(params.speed)
    start = np.asarray(params.tolerance_start, np.float64) - TIME_TOL
    service = np.asarray(params.service, np.float64)
    end = np.asarray(params.tolerance_end, np.float64) + TIME_TOL + service
    legs = np.array(distances, dtype=np.float64)[1:, 1:] / speed
    np.fill_diagonal(legs, np.inf)
    shortest = float(legs.min()) if len(legs) > 1 else 0.0
    need = 1
    for a in np.unique(start):
        inside = start >= a
        order = np.argsort(end[inside], kind="stable")
        span = end[inside][order] - a
        work = np.cumsum(service[inside][order]) + np.arange(1, len(order) + 1) * shortest
        need = max(need, math.ceil(float(np.max(work / (span + shortest))) - 1e-9))
    return need


def _conflict_clique(params: Params, distances: np.ndarray) -> list[int]:
    """Point indices (0..n-1) that conflict pairwise in time (see :func:`fleet_lower_bound`)."""
    d = shortest_flights(distances)
    speed = float(params.speed)
    earliest = np.maximum(d[0, 1:] / speed, np.asarray(params.tolerance_start, np.float64))
    done = earliest + np.asarray(params.service, np.float64)
    reach = done[:, None] + d[1:, 1:] / speed           # (n, n) arrival at j after i
    after = reach <= np.asarray(params.tolerance_end, np.float64)[None, :] + TIME_TOL
    conflict = ~(after | after.T)
    np.fill_diagonal(conflict, False)
    clique: list[int] = []
    for k in np.argsort(-conflict.sum(axis=1), kind="stable"):
        if all(conflict[k, c] for c in clique):
            clique.append(int(k))
    return clique


def point_findings(params: Params, distances: np.ndarray, ids) -> list[Finding]:
    """The points that no UAV can serve, each with the reason: it cannot arrive within the
    tolerance window, nor fly there and back on a battery (by the shortest flights of
    :func:`shortest_flights`, which are the direct legs where the triangle inequality holds),
    nor carry the load.

    Args:
        params: one run's parameters. distances: (n + 1, n + 1) metres, the depot first.
        ids: the points' ids, in order.
    """
    d = shortest_flights(distances)
    p = params.arrays()
    arrival = d[0, 1:] / p["speed"]
    battery = ((d[0, 1:] + d[1:, 0]) / p["speed"] / p["cruise_limit"]
               + p["service"] / p["hover_limit"])
    findings = []
    for k, point in enumerate(ids):
        if arrival[k] > p["tolerance_end"][k] + TIME_TOL:
            findings.append(Finding(int(point), (
                f"its tolerance window closes at {p['tolerance_end'][k]:g} s, before the "
                f"earliest arrival at {arrival[k]:.1f} s ({d[0, k + 1]:.1f} m from the depot)")))
        if battery[k] > 1 + BATTERY_TOL:
            findings.append(Finding(int(point), (
                f"the shortest round trip to it uses {100 * battery[k]:.0f} % of a battery "
                f"({d[0, k + 1] + d[k + 1, 0]:.1f} m of flight, {p['service'][k]:g} s of "
                "inspection)")))
        if p["load"][k] > p["capacity"] * (1 + BATTERY_TOL):
            findings.append(Finding(int(point), (
                f"its load {p['load'][k]:g} exceeds a UAV's capacity {p['capacity']:g}")))
    return findings


def diagnose(params: Params, distances: np.ndarray, ids) -> list[Finding]:
    """Every finding: the points no UAV can serve, and a fleet below the lower bound."""
    findings = point_findings(params, distances, ids)
    needed, fleet = fleet_lower_bound(params, distances), int(params.fleet)
    if needed > fleet:
        findings.append(Finding(None, (
            f"{fleet} UAV(s) available, but any plan needs at least {needed} (total inspection "
            "and shortest flights exceed the fleet's batteries)")))
    return findings


def check_scenario(scenario, overrides=None, flight_map=None) -> list[Finding]:
    """:func:`diagnose` for a scenario, with parameter overrides (the names of docs/scenarios.md) applied.

    Examples:
        >>> from jaxga import load_scenario
        >>> check_scenario(load_scenario("factory20-open"))
        []
        >>> print(check_scenario(load_scenario("factory20-open"), {"speed": 0.01})[0])
        point 1: its tolerance window closes at 888 s, before the earliest arrival at 10523.8 s (105.2 m from the depot)
    """
    from .distances import flight_map as scenario_flight_map
    from .overrides import with_overrides
    from .params import params_from_scenario

    scenario.require_single_fleet("the feasibility checks")
    fm = flight_map if flight_map is not None else scenario_flight_map(scenario)
    params = with_overrides(params_from_scenario(scenario), overrides or {})
    return diagnose(params, fm.distances, scenario.node_ids[1:])
