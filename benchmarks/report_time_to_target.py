"""The BENCHMARKS.md section of ``time_to_target.py``: a table per policy and a chart."""

from __future__ import annotations

from pathlib import Path

import numpy as np

FIGURES = Path(__file__).parent / "figures"


def _seconds(value) -> str:
    return "not reached" if value is None else f"{value:.2f}"


def chart(policy: str, data: dict, path: Path) -> Path:
    """Best cost against wall time (log scale): median and range over seeds per planner, and
    OR-Tools' best so far."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.2), layout="constrained")
    ax = fig.subplots()
    target = data["target"]
    for planner, curve in data["curves"].items():
        seconds = np.maximum(np.asarray(curve["seconds"], float), 1e-2)
        if "median" in curve:
            (line,) = ax.plot(seconds, np.asarray(curve["median"], float),
                              label=f"{planner} (median, range over seeds)")
            ax.fill_between(seconds, np.asarray(curve["low"], float),
                            np.asarray(curve["high"], float), color=line.get_color(), alpha=0.2)
        elif len(seconds):
            ax.step(seconds, curve["best"], where="post", color="black", label=planner)
    ax.axhline(target, color="grey", linestyle=":", label=f"best known {target:.4f}")
    # Tall enough for every planner's final median: the differences sit in the last yuan.
    finals = [c["median"][-1] for c in data["curves"].values()
              if "median" in c and c["median"] and np.isfinite(c["median"][-1])]
    top = max([target * 1.0025] + [f + 0.002 * target for f in finals])
    ax.set(xscale="log", xlabel="wall time (s): GA run time after compilation; OR-Tools' solve",
           ylabel="best plan cost (yuan)", ylim=(target * 0.9998, top),
           title=f"factory20-open, policy {policy}: best cost against wall time")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def section(doc: dict, machine: str) -> list[str]:
    """Per policy: each planner's time until every seed of a setting holds its best known
    plan, and how many seeds got there; the chart of the base setting."""
    lines = [
        f"## Time to target: the paper study until every seed holds the best known plan "
        f"({doc['scenario']}, {doc['seeds']} seeds)", "",
        f"`benchmarks/time_to_target.py`, {doc['date']}: {machine}. Targets: the best known "
        "plans of `benchmarks/reference/` (most proven optimal), within a relative "
        f"{doc['rtol']:g}. jaxga: one batched call of the settings x "
        f"{doc['seeds']} seeds per planner, each run searching until it holds its setting's "
        "target (`stop.TargetCost`), the call until every run does or the cap; a setting's "
        "time is the call's GA run time (after compilation) at the end of the generation its "
        "last seed got there (each generation timed by the progress callback, generation 0 by "
        "a call of its own; rows measured before 2026-12-20 ran every run to the end and timed "
        "the generations evenly), so the settings of a call "
        "share one call's time. OR-Tools (fuzzy-window model of `solvers.py`): one solve per "
        "setting, its solutions scored by jaxga's oracle; time of the first at the target.",
    ]
    for policy, data in doc["policies"].items():
        planners, keys = data["planners"], data.get("settings", doc.get("settings"))
        names = list(planners)
        cap = f" (cap {data['cap_s']:.0f} s per call)" if "cap_s" in data else ""
        lines += ["", f"### Policy `{policy}`{cap}", "",
                  "| setting | best known | " + " | ".join(
                      f"{n}: s (seeds at target)" if n != "OR-Tools" else f"{n}: s (best)"
                      for n in names) + " |",
                  "| --- | ---: |" + " ---: |" * len(names)]
        for k, key in enumerate(keys):
            cells = []
            for name in names:
                row = planners[name]
                if name == "OR-Tools":
                    best = row["best_cost"][k]
                    cells.append(f"{_seconds(row['time_to_target_s'][k])} "
                                 f"({'-' if best is None else f'{best:.4f}'})")
                else:
                    cells.append(f"{_seconds(row['time_to_target_s'][k])} "
                                 f"({row['at_target'][k]}/{doc['seeds']})")
            lines.append(f"| {key} | {data['targets'][k]:.4f} | " + " | ".join(cells) + " |")
        summary = []
        for name in names:
            times = planners[name]["time_to_target_s"]
            reached = sum(t is not None for t in times)
            extra = (f", call {planners[name]['run_s']:.0f} s run + "
                     f"{planners[name]['compile_s']:.0f} s compile" if "run_s" in planners[name]
                     else f", {planners[name]['time_limit_s']:g} s per setting")
            when = planners[name].get("date")
            extra += f", measured {when}" if when and when != doc["date"] else ""
            summary.append(f"{name}: {reached}/{len(keys)} settings{extra}")
        lines += ["", "Settings at target: " + "; ".join(summary) + "."]
        if (plain := data.get("default_call")) is not None:
            full = sum(a == doc["seeds"] for a in plain["at_target"])
            lines += ["", f"The study as a user runs it (one `memetic` call, `solve`'s default "
                      f"stop, no target, measured {plain['date']}): {full}/{len(keys)} settings "
                      f"with every seed at the best known plan, {plain['run_s']:.0f} s run + "
                      f"{plain['compile_s']:.0f} s compile, {plain['generations_done']} "
                      "generations (each run stops once its best has not improved for 10)."]
        path = chart(policy, data["convergence"], FIGURES / f"time-to-target-{policy}.png")
        lines += ["", f"![time to target, {policy}](benchmarks/figures/{path.name})"]
    return lines
