"""Random but realistic factory scenarios, each with a known feasible plan (docs/scenarios.md).

A generated scenario looks like the shipped ``factory20``: a 100 x 100 x 50 m map at 1 m (by
default) with a few halls (boxes), one or two stacks or tanks (vertical cylinders) and one or
two no-fly zones (full-height boxes); a depot on the ground near a corner; inspection points on
the ground, beside walls, above roofs and around stacks; inspection times of 30-60 s as in the
paper; and the paper's fleet and cost rates (Table 3). Every number is drawn from the seed, so a
seed gives the same document on every machine. The map has a random stream of its own: one seed
gives the same factory whatever the number of points.

The modules: :mod:`.options` (what may be asked, checked), :mod:`.layout` (obstacles and
points, free space connected by construction), :mod:`.plan` (the known plan and the windows
around it), :mod:`.document` (the scenario document and its TOML file).

The windows are satisfiable by construction (:mod:`.plan`): the known plan flies every route
as a no-wait schedule, each agreed window holds its planned start with slack on both sides, and
the plan is then feasible, with no window penalty, under every timing policy (docs/model.md):

- ``no_wait``: the planned take-off puts every start in its agreed window, so the optimal
  take-off does too.
- ``flexible``: the planned starts cost nothing, so the optimal ones cost nothing.
- ``wait``: the take-off ``max(0, s_1 - t_01)`` is at most ``t0``; by induction each start
  ``b_k = max(arrival, s_k)`` lies in ``[s_k, a_k]``, inside the agreed window.

Hover waiting, under ``wait`` and in the earliest optimal ``flexible`` schedule, adds up to at
most ``a_1 - s_1`` seconds per route (the first point's early slack), and the route sizes are
chosen so that the battery holds with that much waiting on top of the inspections.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from ..distances import flight_map
from ..grid import Grid, occupancy, reachable
from ..scenario_io import scenario_from_document
from .document import format_routes, scenario_document, scenario_text, write_scenario
from .fleet import centre_cells, with_fleet
from .layout import cell_centre, draw_map, draw_points, in_metres
from .options import Options, check_options
from .plan import planned_arrivals, sweep_routes, windows_around

__all__ = ["Generated", "Options", "format_routes", "generate", "scenario_text", "write_scenario"]


class Generated(NamedTuple):
    """A generated scenario: ``document`` (docs/scenarios.md, as :meth:`Scenario.to_document`
    gives it)
    and ``plan``, the known feasible routes by point id, depot left out (with several
    centres or types, each flown by type ``t1`` from centre ``c1``: :data:`jaxga.generate.document.KNOWN_VEHICLE`)."""

    document: dict[str, Any]
    plan: list[list[int]]


def generate(points: int, seed: int, **options: Any) -> Generated:
    """A random factory scenario with ``points`` inspection points and a known feasible plan.

    Computes the scenario's shortest-path distances once (through :func:`jaxga.flight_map`, so
    they land in the on-disk cache and evaluating the scenario later is instant).

    Args:
        points: number of inspection points, >= 1.
        seed: non-negative integer; the same seed and options give the same document.
        **options: fields of :class:`Options` (``shape=(40, 40, 20)``, ``route_size=(3, 6)``).

    Returns:
        ``(document, plan)``: the document loads with
        :func:`jaxga.scenario_io.scenario_from_document`; the plan is feasible under the
        policies ``wait``, ``no_wait`` and ``flexible``.

    Raises:
        ParameterError: an unknown option, a value out of range, or points that do not fit.

    Examples:
        >>> from jaxga.scenario_io import scenario_from_document
        >>> document, plan = generate(6, seed=1, shape=(30, 30, 10))
        >>> scenario = scenario_from_document(document)
        >>> scenario.n, sorted(i for route in plan for i in route) == list(range(1, 7))
        (6, True)
    """
    opts = check_options(points, seed, options)
    map_rng, point_rng, plan_rng, window_rng, fleet_rng = (
        np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(5))
    depot, obstacles = draw_map(map_rng, opts)
    grid = Grid(opts.shape, opts.resolution, tuple(in_metres(ob, opts.resolution)
                                                   for ob in obstacles))
    region = reachable(occupancy(grid), depot)
    cells = draw_points(point_rng, points, depot, obstacles, region)
    service = point_rng.integers(opts.service[0], opts.service[1] + 1, size=points).astype(float)

    depot_m = cell_centre(depot, opts.resolution)
    positions = [cell_centre(c, opts.resolution) for c in cells]
    # A draft with empty windows: the distances depend on the map and the positions alone.
    draft = scenario_document(opts, points, seed, grid, depot_m, positions, service,
                              windows=np.zeros((points, 2)), tolerances=np.zeros((points, 2)),
                              fleet=points)
    scenario = scenario_from_document(draft, source="<generate>")
    distances = flight_map(scenario).distances
    max_wait = opts.early_slack[1] + 1.0  # the window start is floored to a whole second
    routes = sweep_routes(plan_rng, scenario.node_positions, distances, service, opts, max_wait)
    arrivals = np.zeros(points)
    for route in routes:
        takeoff = float(np.round(plan_rng.uniform(*opts.takeoff)))
        arrivals[np.asarray(route) - 1] = planned_arrivals(route, takeoff, distances, service,
                                                           opts.speed)
    windows, tolerances = windows_around(window_rng, arrivals, opts)
    fleet = len(routes) + int(plan_rng.integers(opts.spare_uavs[0], opts.spare_uavs[1] + 1))
    document = scenario_document(opts, points, seed, grid, depot_m, positions, service,
                                 windows, tolerances, fleet)
    if opts.depots > 1 or opts.types > 1:
        centres = centre_cells(fleet_rng, opts.depots, depot, region, {depot, *cells})
        document = with_fleet(document, opts, fleet_rng, centres, opts.types)
    return Generated(scenario_from_document(document, source="<generate>").to_document(),
                     [[int(i) for i in route] for route in routes])
