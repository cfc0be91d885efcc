"""Settings of the memetic search side by side, each given the same GA time per instance.

For each instance, one memetic batch of 4 seeds per setting (a ``jaxga.SearchConfig``: the
default, or the default with the named fields changed), each given the same seconds of GA
run time (compilation apart), in one process one after the other. Instances: Solomon names
(100 customers; against their best known vehicles and distance) or ``genN:S`` (the factory
``jaxga generate --points N --seed S`` writes, policy ``wait``; against the generator's known
plan). Writes ``benchmarks/results/search_options.json`` and prints a markdown table of every
seed's vehicles (or UAVs) and the range of their distance (or cost) per setting
(docs/algorithm.md quotes it).

    python benchmarks/search_options.py --budget 20 --settings default rounds=2,eject_moves=None
    python benchmarks/search_options.py --settings infeasible=16 default --instances R105 RC101
"""

from __future__ import annotations

import argparse
import ast
import time

import jaxga  # first: it sets up the host devices before JAX starts
from jaxga.generate import generate
from jaxga.params import params_from_scenario
from jaxga.scenario_io import scenario_from_document

from common import write_result
from solomon import DATA, SEEDS, references, scenario_of
from solvers import scored

DEFAULT_INSTANCES = ("R105", "RC101", "R102", "RC106", "C101", "R201", "R205", "gen100:11")
DEFAULT_SETTINGS = ("default", "rounds=2,eject_moves=None")


def search_config(setting: str) -> jaxga.SearchConfig:
    """``default``, or comma-separated ``field=value`` changes of the default (values are
    Python literals: ``None``, numbers, ``True``)."""
    if setting == "default":
        return jaxga.SearchConfig()
    fields = {}
    for item in setting.split(","):
        name, sign, value = item.partition("=")
        try:
            fields[name] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            raise SystemExit(f"--settings: {item!r}: expected field=value, the value a Python "
                             "literal") from None
        if not sign:
            raise SystemExit(f"--settings: {item!r}: expected field=value")
    return jaxga.SearchConfig(**fields)


def instance(name: str) -> tuple:
    """(scenario, reference {"vehicles", "distance" or "cost"}, the plan's measure)."""
    if name.startswith("gen"):
        points, _, seed = name[3:].partition(":")
        generated = generate(int(points), int(seed or 0), policy="wait")
        scenario = scenario_from_document(generated.document)
        index_of = {int(pid): k for k, pid in enumerate(scenario.node_ids)}
        known = [[index_of[pid] for pid in route] for route in generated.plan]
        score = scored(scenario, jaxga.flight_map(scenario), params_from_scenario(scenario),
                       known)["wait"]
        return scenario, {"vehicles": score["uavs"], "cost": round(score["cost"], 2)}, "cost"
    return scenario_of(DATA, name, 100), references(DATA, 100)[name], "distance"


def runs(scenario, budget: float, search: jaxga.SearchConfig, measure: str) -> dict:
    """Each seed's vehicles and distance (or cost) of one batch, and its generations."""
    started = time.perf_counter()
    result = jaxga.solve(scenario, variant="memetic", seeds=SEEDS, time_limit=budget,
                         generations=10**6, patience=10**6, search=search)
    return {"wall_s": time.perf_counter() - started, "run_s": result.run_s,
            "compile_s": result.compile_s, "generations": result.generations_done,
            "seeds": [{"vehicles": p.uavs, measure: round(getattr(p, measure), 2),
                       "feasible": p.feasible} for p in result.plans]}


def table(records: list[dict], settings: list[str]) -> str:
    """Markdown: per instance, the seeds' vehicles and measure range under each setting."""
    def cell(run, measure):
        vehicles = ",".join(str(s["vehicles"]) for s in run["seeds"])
        values = [s[measure] for s in run["seeds"]]
        return f"{vehicles} ({min(values):.2f}-{max(values):.2f}), {run['generations']} gen."

    lines = ["| instance | reference | " + " | ".join(settings) + " |",
             "| --- | --- |" + " --- |" * len(settings)]
    for r in records:
        ref, measure = r["reference"], r["measure"]
        lines.append(f"| {r['instance']} | {ref['vehicles']} / {ref[measure]:.2f} | "
                     + " | ".join(cell(r["runs"][s], measure) for s in settings) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=20.0,
                        help="seconds of GA run time per batch (default 20)")
    parser.add_argument("--instances", nargs="+", default=list(DEFAULT_INSTANCES),
                        help="Solomon names (100 customers) or genN:S generated factories")
    parser.add_argument("--settings", nargs="+", default=list(DEFAULT_SETTINGS),
                        help="'default' or field=value,... changes of jaxga.SearchConfig()")
    args = parser.parse_args()
    configs = {s: search_config(s) for s in args.settings}  # bad fields fail before any run
    records = []
    for name in args.instances:
        scenario, reference, measure = instance(name)
        records.append({"instance": name, "reference": reference, "measure": measure,
                        "runs": {s: runs(scenario, args.budget, c, measure)
                                 for s, c in configs.items()}})
        path = write_result("search_options", {"budget_s": args.budget, "seeds": SEEDS,
                                               "settings": args.settings,
                                               "instances": records})
        print(table(records[-1:], args.settings).splitlines()[-1], flush=True)
    print(table(records, args.settings))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
