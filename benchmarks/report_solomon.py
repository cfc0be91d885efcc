"""The BENCHMARKS.md sections of ``solomon.py``: a summary per class, every instance, a chart."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

FIGURES = Path(__file__).parent / "figures"
PLANNERS = (("jaxga", "jaxga best of 4"), ("pyvrp", "PyVRP"), ("ortools", "OR-Tools"))


def best_seed(record: dict) -> dict:
    """jaxga's best seed: feasible first, then fewest vehicles, then least distance."""
    return min(record["jaxga"]["seeds"],
               key=lambda s: (not s["feasible"], s["vehicles"], s["distance"]))


def plan_of(record: dict, planner: str) -> dict | None:
    """A planner's scored plan of an instance (None: no plan, or not run)."""
    if planner == "jaxga":
        return best_seed(record)
    return (record.get(planner) or {}).get("plan")


def gap(plan: dict | None, reference: dict) -> float | None:
    """Distance gap to the reference, percent (None without a feasible plan)."""
    if plan is None or not plan["feasible"]:
        return None
    return 100.0 * (plan["distance"] - reference["distance"]) / reference["distance"]


def _cell(plan: dict | None, reference: dict) -> str:
    if plan is None:
        return "none"
    if not plan["feasible"]:
        return f"{plan['vehicles']} / {plan['distance']:.2f} (infeasible)"
    return f"{plan['vehicles']} / {plan['distance']:.2f} ({gap(plan, reference):+.2f} %)"


def summary(records: list[dict], planners, hierarchical: bool) -> list[dict]:
    """Per class and planner: instances (where it ran), feasible plans, plans at the
    reference (no more vehicles when ``hierarchical``, and no longer), feasible plans with
    no more vehicles than the reference, vehicles above the
    reference in sum, and the mean distance gap over the plans that are comparable: with the
    reference's vehicles under the hierarchical objective, every feasible plan under the
    distance objective."""
    rows = []
    for cls in dict.fromkeys(r["class"] for r in records):
        mine = [r for r in records if r["class"] == cls]
        for planner, _ in planners:
            ran = [r for r in mine if planner in r]  # a peer may not have run everywhere
            plans = [(plan_of(r, planner), r["reference"]) for r in ran]
            ok = [(p, ref) for p, ref in plans if p is not None and p["feasible"]]
            same = [(p, ref) for p, ref in ok
                    if not hierarchical or p["vehicles"] == ref["vehicles"]]
            gaps = [gap(p, ref) for p, ref in same]
            rows.append({"class": cls, "planner": planner, "instances": len(ran),
                         "feasible": len(ok),
                         "at_reference": sum(
                             (not hierarchical or p["vehicles"] <= ref["vehicles"])
                             and p["distance"] <= ref["distance"] + 0.005 for p, ref in ok),
                         "at_vehicles": sum(p["vehicles"] <= ref["vehicles"] for p, ref in ok),
                         "vehicles_above": sum(max(p["vehicles"] - ref["vehicles"], 0)
                                               for p, ref in ok),
                         "compared": len(same),
                         "mean_gap": float(np.mean(gaps)) if gaps else None})
    return rows


def chart(rows: list[dict], planners, title: str, ylabel: str, path: Path) -> Path:
    """Per class, bars per planner: the mean distance gap, and the vehicles above the
    reference summed."""
    from matplotlib.figure import Figure

    classes = list(dict.fromkeys(r["class"] for r in rows))
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    gaps, extra = fig.subplots(1, 2)
    width = 0.8 / len(planners)
    for k, (planner, label) in enumerate(planners):
        mine = {r["class"]: r for r in rows if r["planner"] == planner}
        x = np.arange(len(classes)) + (k - (len(planners) - 1) / 2) * width
        gaps.bar(x, [np.nan if mine[c]["mean_gap"] is None else mine[c]["mean_gap"]
                     for c in classes], width, label=label)
        extra.bar(x, [mine[c]["vehicles_above"] for c in classes], width, label=label)
    gaps.axhline(0.0, color="black", linewidth=0.8)
    gaps.set(xticks=np.arange(len(classes)), xticklabels=classes, ylabel=ylabel)
    extra.set(xticks=np.arange(len(classes)), xticklabels=classes,
              ylabel="vehicles above the reference, summed over the class")
    gaps.legend()
    fig.suptitle(title)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def _pool_of(records: list[dict]) -> str:
    """How jaxga's runs of these records removed routes (docs/algorithm.md), class by class:
    records made before the pool was on by default from 100 points hold no ``pool_steps``
    and ran without it."""
    by_steps: dict[int, list[str]] = {}
    for r in records:
        names = by_steps.setdefault(r["jaxga"].get("pool_steps") or 0, [])
        if r["class"] not in names:
            names.append(r["class"])
    if list(by_steps) == [0]:
        return "without route removal by the ejection pool"
    return "route removal by the ejection pool: " + "; ".join(
        ("none" if k == 0 else f"{k} steps") + " on " + ", ".join(names)
        for k, names in sorted(by_steps.items(), reverse=True))


def _listed(dates: list[str]) -> str:
    """One date, or each date with the number of instances of that date."""
    counts = sorted(Counter(dates).items())
    if len(counts) == 1:
        return counts[0][0]
    return ", ".join(f"{d}: {k} instances" for d, k in counts)


def _dates_of(doc: dict) -> str:
    """When the records were measured, and the peers' plans where they are older."""
    dated = [(r.get("date", doc["date"]), r) for r in doc["instances"]]
    peers = [(r.get("peers_date", d), d) for d, r in dated if "pyvrp" in r or "ortools" in r]
    text = _listed([d for d, _ in dated])
    if all(p == d for p, d in peers):
        return text
    return f"{text}; the peers' plans {_listed([p for p, _ in peers])}"


def section(doc: dict, machine: str) -> list[str]:
    """The section of one ``solomon<customers>-<budget>s.json``."""
    records, customers = doc["instances"], doc["customers"]
    planners = [p for p in PLANNERS if p[0] == "jaxga" or any(p[0] in r for r in records)]
    reference = ("best known values (`bks.csv`, hierarchical: vehicles, then distance; double "
                 "precision)" if customers == 100 else
                 "the literature's values of the cut (`optimal_small.csv`: distance objective, "
                 "distances truncated to one decimal)")
    versions = ", ".join(f"{k} {v}" for k, v in doc["peer_versions"].items())
    alone = len(planners) == 1
    command = (f"benchmarks/solomon.py --customers {customers} --budget {doc['budget_s']:g}"
               + (" --no-peers" if alone else ""))
    lines = [f"## Solomon VRPTW, {customers} customers, {doc['budget_s']:g} s per "
             + ("instance, jaxga alone" if alone else "planner"), "",
             f"`{command}`, {_dates_of(doc)}: {machine}"
             + ("" if alone else f"; {versions}") + f". Against {reference}. "
             f"jaxga: memetic, {doc['seeds']} seeds in one call, a time limit of "
             f"{doc['budget_s']:g} s of GA run time checked after every generation (the run "
             "ends with the generation in which it passed: its GA seconds are shown), "
             "compilation apart, "
             + _pool_of(records)
             + ("" if alone else "; the peers get the budget of wall time")
             + ". Every plan scored by jaxga's evaluator: vehicles / distance (gap).", ""]
    hierarchical = customers == 100
    rows = summary(records, planners, hierarchical)
    compared = ("over the plans with the reference's vehicles (how many)" if hierarchical
                else "over the feasible plans")
    lines += [f"Per class: plans at the reference value or better ({'vehicles, then distance' if hierarchical else 'distance'}), plans with the reference's "
              "vehicles or fewer, vehicles above the reference summed over the class, and the "
              f"mean distance gap {compared}.", "",
              "| class | planner | instances | feasible | at reference | at its vehicles | "
              "vehicles above it, in sum | mean distance gap |",
              "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    label = dict(planners)
    for r in rows:
        shown = "-" if r["mean_gap"] is None else f"{r['mean_gap']:+.2f} %"
        if hierarchical:
            shown += f" ({r['compared']})"
        lines.append(f"| {r['class']} | {label[r['planner']]} | {r['instances']} | "
                     f"{r['feasible']} | {r['at_reference']} | {r['at_vehicles']} | "
                     f"{r['vehicles_above']} | {shown} |")
    lines += ["", "With the reference's vehicles or fewer, in all: " + ", ".join(
        f"{label[p]}: {sum(r['at_vehicles'] for r in rows if r['planner'] == p)} of "
        f"{sum(r['instances'] for r in rows if r['planner'] == p)}" for p, _ in planners)
        + "."]
    figure = chart(rows, planners, f"Solomon, {customers} customers, {doc['budget_s']:g} s "
                                   f"per {'instance' if alone else 'planner'}: against the "
                                   "reference, per class",
                   "mean distance gap (%)" + (", plans with the reference's vehicles"
                                              if hierarchical else ""),
                   FIGURES / f"solomon-{customers}-{doc['budget_s']:g}s.png")
    lines += ["", f"![distance gap per class](benchmarks/figures/{figure.name})", "",
              "| instance | reference | " + " | ".join(label for _, label in planners)
              + " | jaxga worst of 4 | jaxga generations | jaxga GA s |",
              "| --- | ---: | " + " | ".join("---:" for _ in planners) + " | ---: | ---: | ---: |"]
    for r in records:
        ref = r["reference"]
        worst = max(r["jaxga"]["seeds"], key=lambda s: (not s["feasible"], s["vehicles"],
                                                        s["distance"]))
        lines.append(f"| {r['instance']} | {ref['vehicles']} / {ref['distance']:.2f} | "
                     + " | ".join(_cell(plan_of(r, p), ref) if p in r else "not run"
                                  for p, _ in planners)
                     + f" | {_cell(worst, ref)} | {r['jaxga']['generations']} | "
                     f"{r['jaxga']['run_s']:.0f} |")
    return lines
