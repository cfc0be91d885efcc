"""Distance matrix and paths for large point sets on the factory20 map (scaling to many points).

For 20, 100, 200, 500 and 1000 random points on free cells of factory20's grid reachable from its
depot (one seeded draw, so each set contains the smaller ones), times ``jaxga.flight_map``: the
first call (one csgraph Dijkstra per source, then the cache file written) and the second (the
cache read back). The pairwise heapq A* it replaced is loaded from commit ``PAIRWISE_COMMIT``
with ``git show`` and timed on the sizes given by ``--pairwise``; its matrix must equal the new
one bit for bit. Every measurement runs alone in a fresh process, so its peak resident memory
is its own. Run: ``python benchmarks/astar_scaling.py [--sizes 20 200 500 1000]
[--pairwise 20 100] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import os
import resource
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

import jaxga
from common import write_result
from jaxga.grid import cell_of, occupancy, reachable

PAIRWISE_COMMIT = "6a9d6eea8171e18ca445b30d080985e9043eb558"
REPO = Path(__file__).resolve().parents[1]


def scenario_with_points(count: int, seed: int):
    """factory20 with ``count`` random points (metres, cell centres) in its depot's free region,
    none in the depot's cell; the first ``count`` of one seeded permutation."""
    base = jaxga.load_scenario("factory20")
    grid = base.grid
    region = reachable(occupancy(grid), cell_of(grid, base.depot))
    region[cell_of(grid, base.depot)] = False
    free = np.argwhere(region)
    chosen = free[np.random.default_rng(seed).permutation(len(free))[:count]]
    n = len(chosen)
    return dataclasses.replace(
        base, name=f"factory20-random{n}", ids=np.arange(1, n + 1),
        positions=(chosen + 0.5) * grid.resolution, windows=np.tile([0.0, 3600.0], (n, 1)),
        tolerances=np.tile([0.0, 3600.0], (n, 1)), service=np.full(n, 10.0))


def _resident_mb() -> float:
    """Current resident memory of this process, MiB."""
    pages = int(Path("/proc/self/statm").read_text().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def _peak_mb() -> float:
    """Peak resident memory of this process so far, MiB (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**10


def measure_csgraph(count: int, seed: int) -> dict:
    """First (computed, cache written) and second (cache read) ``jaxga.flight_map`` call."""
    scenario = scenario_with_points(count, seed)
    with tempfile.TemporaryDirectory() as cache:
        os.environ["JAXGA_CACHE_DIR"] = cache
        before = _resident_mb()
        start = time.perf_counter()
        fm = jaxga.flight_map(scenario)
        first = time.perf_counter() - start
        peak = _peak_mb()
        start = time.perf_counter()
        again = jaxga.flight_map(scenario)
        cached = time.perf_counter() - start
        (file,) = Path(cache).glob("flightmap-*.npz")
        file_mb = file.stat().st_size / 2**20
    assert np.array_equal(fm.distances, again.distances)
    pairs = count * (count + 1) // 2
    return {
        "first_call_s": first, "cached_call_s": cached, "cache_file_mb": file_mb,
        "resident_before_mb": before, "peak_resident_mb": peak,
        "flight_map_mb": sum(a.nbytes for a in (fm.distances, fm.cells, fm.path_cells,
                                               fm.path_offsets)) / 2**20,
        "turning_cells_per_path": len(fm.path_cells) / pairs,
        "load_average": os.getloadavg()[0],
        "distances": fm.distances,
    }


def _pairwise_module():
    """The ``jaxga.astar`` of ``PAIRWISE_COMMIT`` (pairwise heapq A*), imported from git."""
    source = subprocess.run(["git", "show", f"{PAIRWISE_COMMIT}:jaxga/astar.py"], cwd=REPO,
                            check=True, capture_output=True, text=True).stdout
    path = Path(tempfile.mkdtemp()) / "astar_pairwise.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("jaxga._astar_pairwise", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def measure_pairwise(count: int, seed: int) -> dict:
    """The pairwise A*'s ``compute_flight_map`` on the same points (no cache)."""
    pairwise = _pairwise_module()
    scenario = scenario_with_points(count, seed)
    before = _resident_mb()
    start = time.perf_counter()
    fm = pairwise.compute_flight_map(scenario.grid, scenario.node_positions)
    wall = time.perf_counter() - start
    return {"wall_s": wall, "per_pair_ms": 1e3 * wall / (count * (count + 1) // 2),
            "resident_before_mb": before, "peak_resident_mb": _peak_mb(),
            "load_average": os.getloadavg()[0], "distances": fm.distances}


def _alone(function, *args):
    """Run ``function(*args)`` in a fresh process and return its result."""
    with ProcessPoolExecutor(max_workers=1, mp_context=get_context("spawn")) as pool:
        return pool.submit(function, *args).result()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[20, 200, 500, 1000])
    parser.add_argument("--pairwise", type=int, nargs="*", default=[20, 100],
                        help="sizes on which to time the old pairwise A* too (added to --sizes)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rows = []
    for count in sorted(set(args.sizes) | set(args.pairwise)):
        new = _alone(measure_csgraph, count, args.seed)
        row = {"points": count, "nodes": count + 1, "pairs": count * (count + 1) // 2,
               "csgraph": {k: v for k, v in new.items() if k != "distances"}}
        if count in args.pairwise:
            old = _alone(measure_pairwise, count, args.seed)
            row["pairwise_astar"] = {k: v for k, v in old.items() if k != "distances"}
            row["pairwise_astar"]["equal_to_csgraph"] = bool(
                np.array_equal(old["distances"], new["distances"]))
        print(row)
        rows.append(row)
    path = write_result("astar_scaling", {
        "scenario": "factory20 grid, random points", "seed": args.seed,
        "pairwise_commit": PAIRWISE_COMMIT, "pairwise_sizes": args.pairwise, "sizes": rows})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
