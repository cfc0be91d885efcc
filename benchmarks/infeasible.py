"""The memetic search with and without an infeasible subpopulation, side by side.

For each Solomon instance named (100 customers), one memetic batch of 4 seeds with
``SearchConfig(infeasible=16)`` and one with the default (none), each given the same seconds
of GA run time (compilation apart), in one process one after the other; the vehicles and
distance of every seed beside the best known values. Writes
``benchmarks/results/infeasible.json`` and prints a markdown table (docs/algorithm.md quotes
it).

    python benchmarks/infeasible.py --budget 20 --instances R105 RC101 R102 RC106 C101 R201
"""

from __future__ import annotations

import argparse
import time

import jaxga  # first: it sets up the host devices before JAX starts

from common import write_result
from solomon import DATA, SEEDS, references, scenario_of

SUBPOPULATION = 16
DEFAULT_INSTANCES = ("R105", "RC101", "R102", "RC106", "C101", "R201")


def runs(scenario, budget: float, infeasible: int) -> dict:
    """Each seed's vehicles and distance of one batch, and its generations."""
    started = time.perf_counter()
    result = jaxga.solve(scenario, variant="memetic", seeds=SEEDS, time_limit=budget,
                         generations=10**6, patience=10**6,
                         search=jaxga.SearchConfig(infeasible=infeasible))
    return {"wall_s": time.perf_counter() - started, "run_s": result.run_s,
            "generations": result.generations_done,
            "seeds": [{"vehicles": p.uavs, "distance": round(p.distance, 2),
                       "feasible": p.feasible} for p in result.plans]}


def table(records: list[dict]) -> str:
    """Markdown: per instance, the seeds' vehicles and distance range under each setting."""
    def cell(run):
        vehicles = ",".join(str(s["vehicles"]) for s in run["seeds"])
        distances = [s["distance"] for s in run["seeds"]]
        return f"{vehicles} ({min(distances):.2f}-{max(distances):.2f}), {run['generations']} gen."

    lines = ["| instance | best known | infeasible=16: vehicles of the seeds (distance), "
             "generations | default | ", "| --- | --- | --- | --- |"]
    for r in records:
        ref = r["reference"]
        lines.append(f"| {r['instance']} | {ref['vehicles']} / {ref['distance']:.2f} | "
                     f"{cell(r['infeasible'])} | {cell(r['default'])} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=20.0,
                        help="seconds of GA run time per batch (default 20)")
    parser.add_argument("--instances", nargs="+", default=list(DEFAULT_INSTANCES))
    args = parser.parse_args()
    reference = references(DATA, 100)
    records = []
    for name in args.instances:
        scenario = scenario_of(DATA, name, 100)
        records.append({"instance": name, "reference": reference[name],
                        "infeasible": runs(scenario, args.budget, SUBPOPULATION),
                        "default": runs(scenario, args.budget, 0)})
        path = write_result("infeasible", {"budget_s": args.budget, "seeds": SEEDS,
                                           "subpopulation": SUBPOPULATION,
                                           "instances": records})
        print(table(records[-1:]).splitlines()[-1], flush=True)
    print(table(records))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
