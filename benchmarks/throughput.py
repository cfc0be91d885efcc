"""GA throughput on factory20-open (n = 20, population 300): evaluations per second.

An evaluation is one decoded individual, with the selection, crossover and mutation that made
it. Measured for batches of B = 1, 10 and 160 runs, each split, policies ``wait`` and
``flexible``, with compile time apart from run time, once on one XLA host device and once on
one per core (each in its own process, as the device count is fixed at JAX's start).
With ``--baseline CHECKOUT``, the jaxga package of another checkout (e.g. a git worktree of
an earlier commit) is measured in the same run, first, for before/after ratios.
Run: ``python benchmarks/throughput.py [--generations G] [--baseline CHECKOUT]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

CASES = [("wait", "optimal", 1), ("wait", "optimal", 10), ("wait", "optimal", 160),
         ("wait", "greedy", 1), ("wait", "greedy", 10), ("wait", "greedy", 160),
         ("flexible", "optimal", 10), ("flexible", "greedy", 10)]


def measure(generations: int) -> list[dict]:
    """Run every case in this process; returns one record per case."""
    import jaxga  # first: it sets up the host devices before JAX starts
    import jax
    from jaxga.params import Config

    scenario = jaxga.load_scenario("factory20-open")
    fm = jaxga.flight_map(scenario)
    records = []
    for policy, split, runs in CASES:
        options = dict(seeds=runs, population=300, generations=generations, split=split,
                       policy=policy, flight_map=fm, variant="hybrid", descend=False)
        first = jaxga.solve(scenario, **options)
        again = jaxga.solve(scenario, seed_start=1000, **options)
        config = Config(population=300, generations=generations)
        evaluations = runs * (config.population + generations * config.offspring)
        records.append({"policy": policy, "split": split, "runs": runs,
                        "devices": jax.local_device_count(), "compile_s": first.compile_s,
                        "run_s": again.run_s, "evaluations": evaluations,
                        "evaluations_per_s": evaluations / again.run_s})
        print(json.dumps(records[-1]), file=sys.stderr)
    return records


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=20)
    parser.add_argument("--baseline", metavar="CHECKOUT",
                        help="also measure the jaxga package of this checkout's root folder, "
                             "first, in the same run")
    parser.add_argument("--inner", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.inner:
        print(json.dumps(measure(args.generations)))
        return
    from common import write_result

    root = Path(__file__).resolve().parent.parent
    codes = [("baseline", Path(args.baseline).resolve())] if args.baseline else []
    results, revisions = [], {}
    for code, checkout in codes + [("current", root)]:
        revisions[code] = subprocess.run(["git", "-C", str(checkout), "rev-parse", "--short",
                                          "HEAD"], capture_output=True, text=True).stdout.strip()
        for devices in ("1", str(min(os.cpu_count() or 1, 8))):
            env = {**os.environ, "JAXGA_HOST_DEVICES": devices,
                   "PYTHONPATH": os.pathsep.join([str(checkout), os.environ.get("PYTHONPATH", "")]),
                   "JAXGA_CACHE_DIR": os.environ.get("JAXGA_CACHE_DIR",
                                                     os.path.expanduser("~/.cache/jaxga"))}
            out = subprocess.run([sys.executable, __file__, "--inner", "--generations",
                                  str(args.generations)], env=env, check=True,
                                 capture_output=True, text=True)
            results += [{**case, "code": code} for case in json.loads(out.stdout)]
    path = write_result("throughput", {"scenario": "factory20-open", "population": 300,
                                       "generations": args.generations, "revisions": revisions,
                                       "cases": results})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
