"""What a generated scenario may look like: :class:`Options`, and their checks."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from ..errors import ParameterError
from ..params import POLICIES


@dataclasses.dataclass(frozen=True)
class Options:
    """What a generated scenario may look like. A range ``(low, high)`` includes both ends;
    each value is drawn uniformly from it.

    Attributes:
        shape: cells along x, y, z (at least 20, 20, 5).
        resolution: metres per cell.
        halls, stacks, no_fly: how many buildings, cylinders and no-fly zones to place
            (fewer when the map has no room left).
        route_size: points per route of the known plan (cut shorter where the battery needs).
        service: inspection seconds per point (whole seconds).
        early_slack, late_slack: seconds between the planned start and the agreed window's
            start and end (at least 1).
        tolerance: seconds the tolerance window extends the agreed one on each side.
        hard_share: share of points whose tolerance window is the agreed window.
        takeoff: seconds; take-off time of each route of the known plan.
        spare_uavs: UAVs in the fleet beyond the known plan's routes.
        speed: m/s; cruise_limit, hover_limit: the battery's seconds of flight and of hover
            (alpha and delta; the paper's Table 3 by default).
        policy: the scenario's timing policy (the known plan is feasible under all three).
        name: the scenario's name (default ``factory{points}-s{seed}``).
        depots, types: security centres and UAV types (1 each: a single ``[depot]`` and
            ``[fleet]``; more: :mod:`jaxga.generate.fleet`).
    """

    shape: tuple[int, int, int] = (100, 100, 50)
    resolution: float = 1.0
    halls: tuple[int, int] = (3, 6)
    stacks: tuple[int, int] = (1, 2)
    no_fly: tuple[int, int] = (1, 2)
    route_size: tuple[int, int] = (4, 8)
    service: tuple[int, int] = (30, 60)
    early_slack: tuple[float, float] = (15.0, 100.0)
    late_slack: tuple[float, float] = (15.0, 100.0)
    tolerance: tuple[float, float] = (20.0, 60.0)
    hard_share: float = 0.1
    takeoff: tuple[float, float] = (0.0, 120.0)
    spare_uavs: tuple[int, int] = (0, 2)
    speed: float = 0.8
    cruise_limit: float = 2700.0
    hover_limit: float = 3600.0
    policy: str = "wait"
    name: str | None = None
    depots: int = 1
    types: int = 1


MAX_KINDS = 8  # centres, and UAV types, a generated factory may have


def check_options(points: Any, seed: Any, options: dict[str, Any]) -> Options:
    """The validated options of one call (ranges as tuples)."""
    def fail(name: str, why: str, value: Any) -> ParameterError:
        return ParameterError(f"generate: {name}: {why} (got {value!r})")

    if isinstance(points, bool) or not isinstance(points, int) or points < 1:
        raise fail("points", "expected an integer >= 1", points)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise fail("seed", "expected a non-negative integer", seed)
    fields = {f.name: f for f in dataclasses.fields(Options)}
    for name in options:
        if name not in fields:
            raise fail(name, f"unknown option (known: {', '.join(fields)})", options[name])
    values = {name: tuple(v) if isinstance(v, list) else v for name, v in options.items()}
    opts = Options(**values)

    shape = opts.shape
    if (not isinstance(shape, tuple) or len(shape) != 3
            or not all(isinstance(c, int) and not isinstance(c, bool) for c in shape)
            or min(shape[:2]) < 20 or shape[2] < 5):
        raise fail("shape", "expected 3 integers, at least (20, 20, 5)", shape)
    for name in ("resolution", "speed", "cruise_limit", "hover_limit"):
        value = getattr(opts, name)
        if not _is_number(value) or not 0 < value < math.inf:
            raise fail(name, "expected a positive number", value)
    minimum = {"halls": 0, "stacks": 0, "no_fly": 0, "route_size": 1, "service": 0,
               "early_slack": 1, "late_slack": 1, "tolerance": 0, "takeoff": 0, "spare_uavs": 0}
    integer = {"halls", "stacks", "no_fly", "route_size", "service", "spare_uavs"}
    for name, low in minimum.items():
        value = getattr(opts, name)
        if (not isinstance(value, tuple) or len(value) != 2
                or not all(_is_number(v) and (name not in integer or isinstance(v, int))
                           for v in value)
                or not low <= value[0] <= value[1] or not math.isfinite(value[1])):
            kind = "integers" if name in integer else "numbers"
            raise fail(name, f"expected a range (low, high) of {kind}, {low} <= low <= high", value)
    if not _is_number(opts.hard_share) or not 0 <= opts.hard_share <= 1:
        raise fail("hard_share", "expected a number in [0, 1]", opts.hard_share)
    if opts.policy not in POLICIES:
        raise fail("policy", f"must be one of {', '.join(POLICIES)}", opts.policy)
    for name in ("depots", "types"):
        value = getattr(opts, name)
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_KINDS:
            raise fail(name, f"expected an integer from 1 to {MAX_KINDS}", value)
    if opts.name is not None and (not isinstance(opts.name, str) or not opts.name):
        raise fail("name", "expected a non-empty string", opts.name)
    return opts


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)
