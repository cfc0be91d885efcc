"""The engine on larger factories: generated scenarios of n = 20 .. 500 points.

For each n, a scenario from ``jaxga.generate`` (seed 0), then one batched call of the hybrid
GA (policy ``wait``, optimal split bounded by the batteries, population 300, ``--runs`` runs,
``--generations`` generations, no fleet descent). Records the A* time, compile time, wall
time per generation, evaluations per second, the memory XLA reports for the batch and the
process's peak RSS, and the best plan's feasibility and UAVs against the known plan's.
Run: ``python benchmarks/scaling.py [--sizes 20,50,100,200,500] [--runs 2] [--generations 10]``.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

import jaxga
from jaxga.generate import write_scenario
from common import write_result


def measure(n: int, runs: int, generations: int, folder: Path) -> dict:
    """One size: generate, distances, then the GA batch."""
    clock = time.perf_counter()
    document, plan = jaxga.generate(n, 0)
    generate_s = time.perf_counter() - clock
    path = write_scenario(folder / f"plant{n}.toml", document, plan)
    scenario = jaxga.load_scenario(path)
    fm = jaxga.flight_map(scenario)  # cached by generate
    result = jaxga.solve(scenario, seeds=runs, population=300, generations=generations,
                         flight_map=fm, variant="hybrid", descend=False)
    evaluations = runs * (300 + generations * result.config.offspring)
    best = result.plan()
    record = {
        "points": n, "generate_s": generate_s, "compile_s": result.compile_s,
        "run_s": result.run_s, "per_generation_s": result.run_s / max(generations, 1),
        "evaluations_per_s": evaluations / result.run_s, "memory_bytes": result.memory_bytes,
        "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
        "max_route_points": result.config.max_route_points, "max_routes": result.config.max_routes,
        "feasible": bool(best.feasible), "uavs": best.uavs, "known_plan_uavs": len(plan),
    }
    print(record, flush=True)
    return record


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="20,50,100,200,500")
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--generations", type=int, default=10)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        records = [measure(int(n), args.runs, args.generations, Path(folder))
                   for n in args.sizes.split(",")]
    path = write_result("scaling", {"runs": args.runs, "population": 300,
                                    "generations": args.generations, "sizes": records})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
