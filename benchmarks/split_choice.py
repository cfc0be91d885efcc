"""Which split should be the default: the one reaching the best plans in the least wall time.

For each policy and split, 10 seeds of the hybrid GA (300 x 200, the paper's GA alone, no
fleet descent) on factory20-open in one batched call. Per run: the objective of its best plan
(oracle) and the wall time at which its best penalised cost first came within 0.01 % of the
best plan any run of the policy found (generation reached x wall time per generation; runs
that never get there count as never).
Run: ``python benchmarks/split_choice.py [--seeds N] [--policies wait,flexible]``.
"""

from __future__ import annotations

import argparse

import numpy as np

import jaxga
from common import write_result

SPLITS = ("optimal", "greedy")
TOLERANCE = 1e-4


def time_to_target(best_history: np.ndarray, target: float, run_s: float) -> list[float | None]:
    """Seconds until each run's best came within TOLERANCE of ``target`` (None: never).

    Args:
        best_history: (R, G + 1) best penalised cost per generation of each run.
        target: yuan. run_s: wall seconds of the whole batch (shared out per generation).
    """
    per_generation = run_s / max(best_history.shape[1] - 1, 1)
    reached = best_history <= target * (1 + TOLERANCE)
    return [float(np.argmax(row)) * per_generation if row.any() else None for row in reached]


def measure(policy: str, seeds: int, fm, scenario) -> dict:
    """Both splits under ``policy``: per-run costs, UAVs and times to the common target."""
    results = {split: jaxga.solve(scenario, seeds=seeds, split=split, policy=policy, variant="hybrid",
                                  flight_map=fm, descend=False) for split in SPLITS}
    target = min(float(r.cost.min()) for r in results.values())
    rows = {}
    for split, r in results.items():
        rows[split] = {"cost": r.cost.tolist(), "uavs": r.uavs.tolist(),
                       "feasible": r.feasible.tolist(), "run_s": r.run_s,
                       "compile_s": r.compile_s,
                       "time_to_target_s": time_to_target(r.best_history, target, r.run_s)}
        print(policy, split, f"median {np.median(r.cost):.2f}", f"run {r.run_s:.1f} s")
    return {"target": target, "splits": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--policies", default="wait,flexible")
    args = parser.parse_args()
    scenario = jaxga.load_scenario("factory20-open")
    fm = jaxga.flight_map(scenario)
    policies = {p: measure(p, args.seeds, fm, scenario) for p in args.policies.split(",")}
    path = write_result("split_choice", {"scenario": "factory20-open", "seeds": args.seeds,
                                         "population": 300, "generations": 200,
                                         "tolerance": TOLERANCE, "policies": policies})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
