"""Table 5 on factory20-open: hybrid, aga and sga, 10 seeds each, paper defaults (300 x 200).

Records per variant the best, median and worst cost, the UAV counts, distances, convergence
generations, the wall time of the 10-seed batch and of one run alone, and compile time.
Run: ``python benchmarks/variants.py [--scenario NAME] [--seeds N]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import jaxga
from common import write_result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="factory20-open")
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    scenario = jaxga.load_scenario(args.scenario)
    fm = jaxga.flight_map(scenario)
    rows = {}
    for variant in ("hybrid", "aga", "sga"):
        batch = jaxga.solve(scenario, variant=variant, seeds=args.seeds, flight_map=fm, descend=False)
        batch_wall = batch.run_s
        alone = jaxga.solve(scenario, variant=variant, seeds=[0], flight_map=fm, descend=False)
        again = time.perf_counter()
        jaxga.solve(scenario, variant=variant, seeds=[0], flight_map=fm, descend=False)
        alone_total = time.perf_counter() - again
        best = batch.plan()
        rows[variant] = {
            "cost": batch.cost.tolist(),
            "best_cost": float(batch.cost.min()),
            "median_cost": float(np.median(batch.cost)),
            "worst_cost": float(batch.cost.max()),
            "uavs": batch.uavs.tolist(),
            "distance": batch.distance.tolist(),
            "converged_at": batch.converged_at.tolist(),
            "violations": batch.violations.tolist(),
            "distinct_best_plans": len({tuple(sorted(tuple(r.points) for r in p.routes))
                                        for p in batch.plans}),
            "best_routes": ["-".join(map(str, r.points)) for r in best.routes],
            "compile_s": batch.compile_s,
            "batch_run_s": batch_wall,
            "alone_run_s": alone.run_s,
            "alone_call_s": alone_total,
        }
        print(variant, {k: v for k, v in rows[variant].items() if not isinstance(v, list)})
    path = write_result("variants", {"scenario": args.scenario, "seeds": args.seeds,
                                     "population": 300, "generations": 200, "variants": rows})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
