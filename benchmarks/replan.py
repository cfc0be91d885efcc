"""Re-planning in flight: how long a re-plan of factory20 takes after one event.

The morning plan is a 3-UAV plan of factory20 (302.26 yuan, policy ``wait``); at 600 s one
event happens: a no-fly zone over UAV 1's point, UAV 2 out of service, a new point, a slower
cruise speed, or a point removed and another's window moved. Each event is re-planned twice
in one process (``jaxga.replan.replan``, 4 seeds, 5 s of search at most): the first call
compiles the search for the rest of the day's shape; the second, with the zone or the new
point moved by a metre, shows the time after compilation, distances included (without the
on-disk cache in both calls: the morning map computed in full, the rest of the day's from
it, :mod:`jaxga.remap`). Every plan is the evaluator's; the table gives the plan continued
(the warm start) beside the new plan.

The rest of the day's distances alone (``jaxga.remap.updated_flight_map``, from the former
map, against ``jaxga.distances.compute_flight_map`` in full): factory20 and a generated
100-point factory (seed 11), each with a no-fly zone in the middle, 80 % of the nodes kept
(less those in the zone) and one new node between two points; the two matrices must agree.
Run: ``python benchmarks/replan.py``.
"""

from __future__ import annotations

import dataclasses
import time

import jaxga  # first: it sets up the host devices before JAX starts
import numpy as np
from jaxga.distances import compute_flight_map
from jaxga.generate import generate
from jaxga.grid import Box, cell_of, occupancy
from jaxga.remap import updated_flight_map
from jaxga.replan import replan
from jaxga.scenario_io import scenario_from_document

from common import write_result

SCENARIO = "factory20"
ROUTES = [[2, 19, 11, 7, 9, 20, 10, 13], [14, 5, 12, 6, 3, 4, 1], [15, 16, 18, 8, 17]]
AT = 600.0


def events(shift: float) -> dict[str, dict]:
    """Each event, its geometry moved by ``shift`` metres."""
    return {
        "a no-fly zone over UAV 1": {"obstacles": [
            {"kind": "no_fly", "min": [40.0, 55.0 - shift, 0.0], "max": [52.0, 70.0, 50.0]}]},
        "UAV 2 out of service": {"out_of_service": [2]},
        "a new point": {"points": [{"id": 21, "position": [60.0, 20.0 + shift, 1.0],
                                    "window": [650.0, 760.0], "tolerance": [620.0, 800.0],
                                    "service": 40.0}]},
        "wind: speed 0.6 m/s": {"speed": 0.6 - 0.01 * shift},
        "a point removed, a window moved": {"remove": [13], "changes": [
            {"id": 1, "window": [760.0 + shift, 900.0], "tolerance": [720.0, 940.0]}]},
    }


def timed(morning, event: dict) -> dict:
    started = time.perf_counter()
    done = replan(morning, {"at": AT, **event}, scenario=SCENARIO, use_cache=False)
    wall = time.perf_counter() - started
    return {"wall_s": wall, "compile_s": done.result.compile_s, "search_s": done.result.run_s,
            "after_compilation_s": wall - done.result.compile_s,
            "former": {"cost": done.former.cost, "feasible": done.former.feasible},
            "plan": {"cost": done.plan.cost, "feasible": done.plan.feasible,
                     "uavs": done.plan.uavs},
            "kept_former": done.kept_former, "notes": list(done.notes)}


def distances(scenario) -> dict:
    """The seconds of the rest of the day's distances from the former map and in full."""
    ext = scenario.grid.extent
    zone = Box((0.4 * ext[0], 0.55 * ext[1], 0.0), (0.52 * ext[0], 0.7 * ext[1], ext[2]),
               "no_fly")
    grid = dataclasses.replace(scenario.grid, obstacles=scenario.grid.obstacles + (zone,))
    blocked = occupancy(grid)
    nodes = scenario.node_positions
    kept = [p for p in nodes[:int(0.8 * len(nodes))] if not blocked[cell_of(grid, p)]]
    new = (nodes[1] + nodes[2]) / 2
    positions = np.vstack(kept + ([new] if not blocked[cell_of(grid, new)] else []))
    labels = ["depot"] + [f"node {k}" for k in range(1, len(positions))]
    former = jaxga.flight_map(scenario)
    started = time.perf_counter()
    updated = updated_flight_map(former, grid, positions, labels)
    from_former = time.perf_counter() - started
    started = time.perf_counter()
    full = compute_flight_map(grid, positions, labels)
    in_full = time.perf_counter() - started
    assert np.allclose(updated.distances, full.distances, rtol=1e-12, atol=0.0)
    return {"scenario": scenario.name, "nodes": len(positions), "from_former_s": from_former,
            "in_full_s": in_full}


def main() -> None:
    morning = jaxga.evaluate(jaxga.load_scenario(SCENARIO), ROUTES)
    first, second = events(0.0), events(1.0)
    rows = []
    for name in first:
        rows.append({"event": name, "first": timed(morning, first[name]),
                     "again": timed(morning, second[name])})
        print(name, {k: round(v, 2) for k, v in rows[-1]["again"].items()
                     if isinstance(v, float)})
    large = scenario_from_document(generate(100, 11).document)
    maps = [distances(jaxga.load_scenario(SCENARIO)), distances(large)]
    print(maps)
    path = write_result("replan", {"scenario": SCENARIO, "at": AT,
                                   "morning_cost": morning.cost, "events": rows,
                                   "distances": maps})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
