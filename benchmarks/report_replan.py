"""The BENCHMARKS.md section of ``replan.py``."""

from __future__ import annotations


def _plan(plan: dict) -> str:
    return f"{plan['cost']:.2f}" + ("" if plan["feasible"] else " (infeasible)")


def section(doc: dict, machine: str) -> list[str]:
    """One row per event: the time of a re-plan after compilation and the plans."""
    lines = [
        f"## Re-planning in flight ({doc['scenario']}, one event at {doc['at']:g} s)",
        "",
        f"`benchmarks/replan.py`, {doc['date']}: {machine}. The morning plan: 3 UAVs, "
        f"{doc['morning_cost']:.2f} yuan (policy `wait`). Each event re-planned twice in one "
        "process (4 seeds, at most 5 s of search): the first call compiles; the second, the "
        "event moved by a metre, gives the time after compilation, distances included "
        "(without the on-disk cache: the morning map in full, the rest of the day's from "
        "it). Costs are those of the rest of the day (yuan), by the evaluator.",
        "",
        "| event | first call (s) | compile (s) | again: wall (s) | of it search (s) | plan "
        "continued | new plan | UAVs |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for row in doc["events"]:
        first, again = row["first"], row["again"]
        lines.append(
            f"| {row['event']} | {first['wall_s']:.1f} | {first['compile_s']:.1f} | "
            f"{again['after_compilation_s']:.2f} | {again['search_s']:.2f} | "
            f"{_plan(again['former'])} | {_plan(again['plan'])}"
            + (" (kept)" if again["kept_former"] else "") + f" | {again['plan']['uavs']} |")
    lines += ["", "The rest of the day's distances alone, a no-fly zone in the middle, 80 % of "
              "the nodes kept and one new (the same matrix either way):", "",
              "| map | nodes | from the former map (s) | in full (s) |",
              "| --- | ---: | ---: | ---: |"]
    lines += [f"| {m['scenario']} | {m['nodes']} | {m['from_former_s']:.2f} | "
              f"{m['in_full_s']:.2f} |" for m in doc.get("distances", [])]
    return lines
