"""Regenerate BENCHMARKS.md from every file in benchmarks/results/ (nothing typed by hand).

Run: ``python benchmarks/report.py``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import report_replan
import report_solomon
import report_time_to_target
from common import RESULTS

OUT = Path(__file__).parent.parent / "BENCHMARKS.md"


def _machine(m: dict) -> str:
    return (f"{m['cpu']}, {m['cores']} cores, {m['memory']}; Python {m['python']}, "
            f"jax {m['jax']}, jaxga {m['jaxga']}, backend {m['backend']}")


def variants_section(doc: dict) -> list[str]:
    """Table 5 of the paper: the three variants over seeds."""
    lines = [
        f"## GA variants on {doc['scenario']} ({doc['seeds']} seeds, "
        f"{doc['population']} x {doc['generations']})",
        "",
        f"`benchmarks/variants.py`, {doc['date']}: {_machine(doc['machine'])}.",
        "",
        "| variant | best cost | median | worst | UAVs (runs) | median distance (m) | "
        "median converged at | violations | distinct best plans | batch run (s) | "
        "one run (s) | compile (s) |",
        "| --- | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name, v in doc["variants"].items():
        uavs = _tally(v["uavs"])
        distance = sorted(v["distance"])[len(v["distance"]) // 2]
        converged = sorted(v["converged_at"])[len(v["converged_at"]) // 2]
        lines.append(
            f"| {name} | {v['best_cost']:.2f} | {v['median_cost']:.2f} | {v['worst_cost']:.2f} | "
            f"{uavs} | {distance:.1f} | {converged} | {sum(v['violations'])} | "
            f"{v['distinct_best_plans']} | {v['batch_run_s']:.2f} | {v['alone_run_s']:.2f} | "
            f"{v['compile_s']:.1f} |")
    best = min(doc["variants"].items(), key=lambda kv: kv[1]["best_cost"])
    lines += ["", f"Best plan found ({best[0]}): " + "; ".join(best[1]["best_routes"]) + "."]
    return lines


def throughput_section(doc: dict) -> list[str]:
    """Evaluations per second by batch size, split, policy and device count."""
    lines = [
        f"## Throughput on {doc['scenario']} (population {doc['population']}, "
        f"{doc['generations']} generations timed)",
        "",
        f"`benchmarks/throughput.py`, {doc['date']}: {_machine(doc['machine'])}. An evaluation "
        "is one decoded individual with the selection, crossover and mutation that made it; "
        "compile time is that of a fresh process without the persistent cache.",
        "",
    ]
    current = [c for c in doc["cases"] if c.get("code", "current") == "current"]
    before = {_case(c): c for c in doc["cases"] if c.get("code") == "baseline"}
    if not before:
        lines += ["| policy | split | runs (B) | host devices | evaluations/s | run (s) | "
                  "compile (s) |", "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
        lines += [f"| {c['policy']} | {c['split']} | {c['runs']} | {c['devices']} | "
                  f"{c['evaluations_per_s']:,.0f} | {c['run_s']:.2f} | {c['compile_s']:.1f} |"
                  for c in current]
        return lines
    revisions = doc.get("revisions", {})
    lines += [f"Before (`{revisions.get('baseline', '?')}`) and after "
              f"(`{revisions.get('current', '?')}`), measured one after the other in the same "
              "run.", "",
              "| policy | split | runs (B) | host devices | evaluations/s before | after | "
              "ratio | compile (s) before | after |",
              "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for c in current:
        b = before[_case(c)]
        lines.append(f"| {c['policy']} | {c['split']} | {c['runs']} | {c['devices']} | "
                     f"{b['evaluations_per_s']:,.0f} | {c['evaluations_per_s']:,.0f} | "
                     f"{c['evaluations_per_s'] / b['evaluations_per_s']:.1f}x | "
                     f"{b['compile_s']:.1f} | {c['compile_s']:.1f} |")
    return lines


def _case(c: dict) -> tuple:
    return c["policy"], c["split"], c["runs"], c["devices"]


def _load(doc: dict) -> str:
    """The machine's load average when the script finished (it is shared)."""
    return "load average at the end (1/5/15 min): " + "/".join(
        f"{x:.1f}" for x in doc["load_average"])


def peers_section(doc: dict) -> list[str]:
    """The paper study batched, one run at a time, in NumPy and in DEAP: speed and quality."""
    a = doc["approaches"]
    labels = {"batched": "jaxga, one batched sweep call",
              "one_by_one": "jaxga, one solve call per run",
              "numpy": "plain NumPy (`numpy_ga.py`)", "deap": "DEAP (`deap_ga.py`)"}
    runs = doc["runs"]
    versions = ", ".join(f"{k} {v}" for k, v in doc["peer_versions"].items())
    lines = [
        f"## The paper study four ways on {doc['scenario']} ({len(doc['settings'])} settings x "
        f"{doc['seeds']} seeds, {doc['population']} x {doc['generations']})",
        "",
        f"`benchmarks/peers.py`, {doc['date']}: {_machine(doc['machine'])}; {_load(doc)}; "
        f"{versions}. "
        f"Policy `{doc['policy']}`, variant `{doc['variant']}`, {doc['split']} split, jaxga's "
        f"fleet descent {'on' if doc['descend'] else 'off'}; the same GA (NNC share, "
        "tournament 2, OX, swap, GGAP 0.9, adaptive rates of formula 15, Prins' split with "
        "jaxga's penalised cost) four ways, all in one process. jaxga ran on "
        f"{doc['jaxga_devices']} XLA host device(s); NumPy and DEAP on one core. A run decodes "
        f"{doc['evaluations_per_run']:,} tours in jaxga and NumPy; DEAP decodes only the children "
        "that crossover or mutation changed (its count is the one shown).",
        "",
        "| approach | runs timed | wall per run (s) | evaluations/s | 160 runs (s) | "
        "wall per run / batched's | compile (s) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    unit = a["batched"]["per_run_s"]
    for name, label in labels.items():
        r = a[name]
        study = f"{r['study_s']:.0f}" + (" (extrapolated)" if r["extrapolated"] else "")
        compile_s = f"{r['compile_s']:.1f}" if "compile_s" in r else "-"
        lines.append(f"| {label} | {r['timed_runs']} of {runs} | {r['per_run_s']:.2f} | "
                     f"{r['evaluations_per_s']:,.0f} | {study} | {r['per_run_s'] / unit:.1f} | "
                     f"{compile_s} |")
    lines += [
        "",
        "Runs timed: the first ones of the study taken seed-major (seed 0 of every setting in "
        "the sweep's order, then seed 1, ...); wall per run is their mean, and the study's time "
        "is 160 times it where fewer than 160 ran. The batched row's wall excludes compilation; "
        "one solve call's includes its host work (chunked calls, scoring the best plan).",
        "",
        "| approach | runs | mean cost | jaxga batched, same runs | cheaper / tie / dearer "
        "than jaxga's run | feasible | UAVs (runs) | jaxga's UAVs (runs) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | --- | --- |",
    ]
    for name, label in labels.items():
        q = a[name]["quality"]
        own, ref, vs = q["own"], q["jaxga_same_slots"], q["vs_jaxga"]
        versus = "-" if name == "batched" else f"{vs['cheaper']} / {vs['tie']} / {vs['dearer']}"
        lines.append(f"| {label} | {len(a[name]['cost'])} | {own['mean_cost']:.2f} | "
                     f"{ref['mean_cost']:.2f} | {versus} | {own['feasible']} | "
                     f"{_counts(own['uavs'])} | {_counts(ref['uavs'])} |")
    c = doc["split_check"]
    lines += [
        "",
        "Costs: the mean over the runs of the oracle's objective C of each run's best plan, "
        "yuan, next to jaxga batched's runs of the same settings and seeds (ties within 0.01 "
        "yuan). The peers seed their own generators, so a run compares with jaxga's as a "
        "sample of the same distribution, not run for run. The NumPy split was checked "
        f"(asserted) on {c['tours']} tours, "
        "the 160 best tours of the batched run and 20 random tours per setting: largest "
        f"relative difference {c['max_rel_diff_oracle']:.1e} from jaxga's float64 oracle and "
        f"{c['max_rel_diff_jaxga_fitness']:.1e} from the GA's own float32 fitness. One solve "
        f"call per run reproduced the batched run's best tour in "
        f"{a['one_by_one']['same_best_tour_as_batched']} of {a['one_by_one']['timed_runs']} runs.",
    ]
    return lines


POLICIES = ("wait", "flexible")
PLANNERS = {  # key: (label, the model it optimises)
    "jaxga": ("jaxga", "policy `wait`, optimal split, the paper's GA alone; best of the seeds"),
    "jaxga_descent": ("jaxga + descent", "the same with jaxga's fleet descent"),
    "jaxga_flexible": ("jaxga flexible", "policy `flexible`, greedy split, fleet descent; "
                       "best of the seeds"),
    "ortools_fuzzy": ("OR-Tools fuzzy", "soft windows: theta1 before s_i, theta2 after e_i, "
                      "hard [S_i, E_i]"),
    "ortools_wait": ("OR-Tools wait", "hard start >= s_i, theta2 after e_i, hard E_i"),
    "pyvrp": ("PyVRP", "hard agreed windows [s_i, e_i]"),
}


def _scored(plan: dict | None) -> str:
    """``cost (UAVs)`` of a scored plan, marked when infeasible; ``-`` for no plan."""
    if plan is None:
        return "-"
    return f"{plan['cost']:.2f} ({plan['uavs']})" + ("" if plan["feasible"] else " infeasible")


def _setting(setting: dict) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in setting.items()) or "own parameters"


def solvers_section(doc: dict) -> list[str]:
    """Plans of OR-Tools and PyVRP next to jaxga's, all scored by jaxga's oracle."""
    versions = ", ".join(f"{k} {v}" for k, v in doc["peer_versions"].items())
    u = doc["units"]
    lines = [
        "## Against routing solvers: OR-Tools and PyVRP",
        "",
        f"`benchmarks/solvers.py`, {doc['date']}: {_machine(doc['machine'])}; {_load(doc)}; "
        f"{versions}. "
        f"Each solver gets jaxga's A* distance matrix and {doc['time_limit_s']:g} s per solve; "
        f"jaxga's plan is the best of {doc['seeds']} seeds ({doc['population']} x "
        f"{doc['generations']}). Every plan is scored by jaxga's reference evaluator under "
        "policy `wait` and under `flexible` (cost in yuan, UAVs in brackets). Times are "
        f"integers of {1 / u['time_per_s']:g} s with travel rounded up; OR-Tools costs are "
        f"integers of {1 / u['ortools_cost_per_yuan']:g} yuan, PyVRP's of "
        f"{1 / u['pyvrp_cost_per_yuan']:g} yuan per {1 / u['pyvrp_distance_per_m']:g} m. "
        "Battery: OR-Tools adds `span + flight (delta/alpha - 1) <= delta` per vehicle (exact "
        "for the schedule it picks); PyVRP limits the route duration to min(alpha, delta) "
        "(sufficient, all it can express). jaxga's wall time is its batch's GA run time "
        "shared out per setting (10 runs each; a stage is one GA run of every run, the fleet "
        "descent adding stages); a solver's is its solve call.",
        "",
        "| planner | optimises |",
        "| --- | --- |",
    ]
    lines += [f"| {label} | {model} |" for label, model in PLANNERS.values()]
    for s in doc["scenarios"]:
        lines += ["", f"### {s['scenario']} at its own parameters", "",
                  "| planner | wall (s) | distance (m) | wait: cost (UAVs) | flexible: cost (UAVs) "
                  "| largest battery share, wait / flexible |",
                  "| --- | ---: | ---: | ---: | ---: | ---: |"]
        for key, plan in s["plans"].items():
            wait, flexible = plan["wait"], plan["flexible"]
            wall = f"{plan['wall_s']:.2f}" + (f" ({plan['stages']} stages)"
                                              if plan.get("stages", 1) > 1 else "")
            lines.append(
                f"| {PLANNERS[key][0]} | {wall} | {wait['distance']:.1f} | "
                f"{_scored(wait)} | {_scored(flexible)} | {wait['battery']:.2f} / "
                f"{flexible['battery']:.2f} |" if wait else
                f"| {PLANNERS[key][0]} | {wall} | - | - | - | - |")
        for policy in POLICIES:
            key, best = min(((k, p) for k, p in s["plans"].items()
                             if p[policy] and p[policy]["feasible"]),
                            key=lambda kp: kp[1][policy]["cost"])
            lines += ["", f"Cheapest feasible plan under `{policy}` ({PLANNERS[key][0]}, "
                      f"{best[policy]['cost']:.2f} yuan): " + "; ".join(best["routes"]) + "."]
    peers = [k for k in PLANNERS if k in doc["settings"][0]["plans"] and k != "jaxga"]
    lines += ["", f"### The {len(doc['settings'])} settings of the paper study on "
              f"{doc['sweep_scenario']}", "",
              "| setting | jaxga: wait | flexible | "
              + " | ".join(f"{PLANNERS[k][0]}: wait | flexible" for k in peers) + " |",
              "| --- | " + " | ".join("---: | ---:" for _ in range(len(peers) + 1)) + " |"]
    for s in doc["settings"]:
        cells = [f"{_scored(s['plans'][k]['wait'])} | {_scored(s['plans'][k]['flexible'])}"
                 for k in ["jaxga", *peers]]
        lines.append(f"| {_setting(s['setting'])} | " + " | ".join(cells) + " |")
    lines += ["", "Summary over the settings: how often each solver's plan is feasible, and "
              "its cost against jaxga's plan scored under the same policy (ties within 0.01 "
              "yuan; the mean difference over the settings where both are feasible).", "",
              "| planner | scored under | feasible | cheaper than jaxga | tie | dearer | "
              "mean cost - jaxga's |",
              "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    for key in ["jaxga", *peers]:
        for policy in ("wait", "flexible"):
            lines.append(_summary_row(doc["settings"], key, policy))
    return lines


def _summary_row(settings: list[dict], key: str, policy: str) -> str:
    """One planner under one policy over the settings, against jaxga's plans."""
    feasible = cheaper = tie = dearer = 0
    gaps = []
    for s in settings:
        mine, ref = s["plans"][key][policy], s["plans"]["jaxga"][policy]
        if mine is None or not mine["feasible"]:
            continue
        feasible += 1
        if not ref["feasible"]:
            cheaper += 1
            continue
        gap = mine["cost"] - ref["cost"]
        gaps.append(gap)
        cheaper, tie, dearer = (cheaper + (gap < -0.01), tie + (abs(gap) <= 0.01),
                                dearer + (gap > 0.01))
    mean = f"{sum(gaps) / len(gaps):+.2f}" if gaps else "-"
    if key == "jaxga":
        return f"| jaxga | `{policy}` | {feasible} of {len(settings)} | - | - | - | - |"
    return (f"| {PLANNERS[key][0]} | `{policy}` | {feasible} of {len(settings)} | {cheaper} | "
            f"{tie} | {dearer} | {mean} |")


def _counts(uavs: dict) -> str:
    """``3: 8, 4: 2`` from a mapping of UAV count to runs."""
    return ", ".join(f"{k}: {v}" for k, v in uavs.items())


def _tally(uavs: list) -> str:
    """``3: 8, 4: 2`` from the UAV count of each run."""
    return _counts({k: uavs.count(k) for k in sorted(set(uavs))})


def split_choice_section(doc: dict) -> list[str]:
    """The default split: best plans in the least wall time, per policy."""
    lines = [
        f"## Which split by default ({doc['scenario']}, {doc['seeds']} seeds, "
        f"{doc['population']} x {doc['generations']}, the paper's GA alone)",
        "",
        f"`benchmarks/split_choice.py`, {doc['date']}: {_machine(doc['machine'])}. Target: the "
        f"best plan any run of the policy found; a run reaches it when its best penalised cost "
        f"comes within {100 * doc['tolerance']:g} % (time = generation x the batch's wall time "
        "per generation).",
        "",
        "| policy | split | median cost | best | worst | UAVs (runs) | runs reaching the target | "
        "median time to it (s) | batch run (s) |",
        "| --- | --- | ---: | ---: | ---: | --- | ---: | ---: | ---: |",
    ]
    for policy, p in doc["policies"].items():
        for split, r in p["splits"].items():
            reached = sorted(t for t in r["time_to_target_s"] if t is not None)
            median = f"{reached[len(reached) // 2]:.2f}" if reached else "-"
            lines.append(
                f"| {policy} | {split} | {np.median(r['cost']):.2f} | {min(r['cost']):.2f} | "
                f"{max(r['cost']):.2f} | {_tally(r['uavs'])} | "
                f"{len(reached)} of {len(r['cost'])} | {median} | {r['run_s']:.1f} |")
    return lines


def astar_scaling_section(doc: dict) -> list[str]:
    """Distance matrices for many points: per-source Dijkstra vs the old pairwise A*."""
    lines = [
        f"## Distances for many points ({doc['scenario']})",
        "",
        f"`benchmarks/astar_scaling.py`, {doc['date']}: {_machine(doc['machine'])}. The "
        "matrix and waypoint paths of random free points, by one scipy csgraph Dijkstra search "
        "per node; the pairwise A* it replaced (commit "
        f"{doc['pairwise_commit'][:7]}) where it finishes in reasonable time.",
        "",
        "| points | first call (s) | from cache (s) | peak memory (MB) | cache file (MB) | "
        "pairwise A* (s) | equal distances |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for size in doc["sizes"]:
        new, old = size["csgraph"], size.get("pairwise_astar")
        lines.append(
            f"| {size['points']} | {new['first_call_s']:.1f} | {new['cached_call_s']:.3f} | "
            f"{new['peak_resident_mb']:.0f} | {new['cache_file_mb']:.1f} | "
            + (f"{old['wall_s']:.1f} | {'yes' if old['equal_to_csgraph'] else 'NO'} |" if old
               else "not run | - |"))
    return lines


FIGURES = Path(__file__).parent / "figures"


def scaling_chart(doc: dict, path: Path) -> Path:
    """Time per generation and batch memory against the number of points, log-log."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    sizes = doc["sizes"]
    n = [r["points"] for r in sizes]
    fig = Figure(figsize=(9, 3.6), layout="constrained")
    time_ax, memory_ax = fig.subplots(1, 2)
    time_ax.loglog(n, [r["per_generation_s"] for r in sizes], "o-", label="per generation")
    time_ax.loglog(n, [r["generate_s"] for r in sizes], "s--", label="generate + distances")
    time_ax.set(xlabel="points n", ylabel="seconds",
                title=f"{doc['runs']} runs x population {doc['population']}")
    time_ax.legend()
    memory_ax.loglog(n, [r["memory_bytes"] / 2**20 for r in sizes], "o-", label="batch (XLA)")
    memory_ax.loglog(n, [r["peak_rss_bytes"] / 2**20 for r in sizes], "s--", label="peak RSS")
    memory_ax.set(xlabel="points n", ylabel="MiB", title="memory")
    memory_ax.legend()
    for ax in (time_ax, memory_ax):
        ax.grid(True, which="both", alpha=0.3)
        ax.set_xticks(n, [str(v) for v in n])
        ax.xaxis.set_minor_formatter(NullFormatter())
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def scaling_section(doc: dict) -> list[str]:
    """The GA on generated factories of growing size, with its chart."""
    chart = scaling_chart(doc, FIGURES / "scaling.png")
    lines = [
        f"## Scaling with the number of points (generated factories, {doc['runs']} runs x "
        f"population {doc['population']}, {doc['generations']} generations timed)",
        "",
        f"`benchmarks/scaling.py`, {doc['date']}: {_machine(doc['machine'])}. Policy `wait`, "
        "optimal split bounded by the batteries (points per route), the paper's GA alone; "
        "memory is what XLA reports for the compiled batch (all host devices).",
        "",
        "| points | generate + distances (s) | compile (s) | per generation (s) | "
        "evaluations/s | batch memory (MiB) | peak RSS (MiB) | points per route | "
        "best plan | known plan's UAVs |",
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |",
    ]
    for r in doc["sizes"]:
        plan = f"{r['uavs']} UAVs, {'feasible' if r['feasible'] else 'infeasible'}"
        lines.append(
            f"| {r['points']} | {r['generate_s']:.1f} | {r['compile_s']:.1f} | "
            f"{r['per_generation_s']:.3f} | {r['evaluations_per_s']:,.0f} | "
            f"{r['memory_bytes'] / 2**20:.0f} | {r['peak_rss_bytes'] / 2**20:.0f} | "
            f"{r['max_route_points'] or r['points']} | {plan} | {r['known_plan_uavs']} |")
    return lines + ["", f"![scaling](benchmarks/{chart.relative_to(chart.parent.parent)})"]


def profile_step_section(doc: dict) -> list[str]:
    """Where a generation's time goes."""
    lines = [
        f"## Where a generation's time goes ({doc['scenario']}, population {doc['population']})",
        "",
        f"`benchmarks/profile_step.py`, {doc['date']}: {_machine(doc['machine'])}. One XLA host "
        "device; each part jitted and vmapped over the runs alone, best of several calls.",
        "",
        "| policy | split | runs | decoded per pass | whole generation (s) | "
        "decode of the children (s) | selection, OX, swap, elitism (s) | decode share | "
        "evaluations/s | without the decode |",
        "| --- | --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for c in doc["cases"]:
        tile = c.get("decode_tile")
        per_pass = "all at once" if tile is None else f"{tile} x {c['runs']} runs"
        lines.append(f"| {c['policy']} | {c['split']} | {c['runs']} | {per_pass} | "
                     f"{c['step_s']:.4f} | {c['decode_s']:.4f} | {c['operators_s']:.4f} | "
                     f"{100 * c['decode_share']:.0f} % | {c['evaluations_per_s']:,.0f} | "
                     f"{c['evaluations_per_s'] * c['step_s'] / c['operators_s']:,.0f} |")
    lines += ["", "Decoded per pass: the children of each run that one pass of the split's loop "
              "decodes together (`Config.decode_tile`, which `solve` sets on CPU so that a pass's "
              "state stays near a core's cache); all at once is the engine before the tiling. Without the "
              "decode: the evaluations per second the operators alone would allow one device, "
              "were the decode free."]
    return lines


def targets_section(docs: dict[str, dict]) -> list[str]:
    """The engine's speed targets against the figures measured, and what bounds them."""
    if not {"throughput", "peers", "profile_step"} <= docs.keys():
        return []
    cases = [c for c in docs["throughput"]["cases"] if c.get("code", "current") == "current"]
    most = max(c["devices"] for c in cases)

    def speed(split: str) -> dict:
        return next(c for c in cases if (c["policy"], c["split"], c["runs"], c["devices"])
                    == ("wait", split, 160, most))

    a = docs["peers"]["approaches"]
    greedy, optimal = speed("greedy")["evaluations_per_s"], speed("optimal")["evaluations_per_s"]
    study = 160 * docs["peers"]["evaluations_per_run"] / optimal
    alone = a["one_by_one"]["per_run_s"] / a["batched"]["per_run_s"]
    deap = a["deap"]["per_run_s"] / a["batched"]["per_run_s"]
    compile_s = speed("optimal")["compile_s"]
    rows = [  # (target, asked, met, measured, script)
        ("evaluations/s, greedy split, B = 160", "2,000,000", greedy >= 2e6, f"{greedy:,.0f}",
         "throughput.py"),
        ("evaluations/s, optimal split, B = 160", "1,000,000", optimal >= 1e6, f"{optimal:,.0f}",
         "throughput.py"),
        ("paper study (160 runs x 300 x 200) after compilation", "< 10 s", study < 10,
         f"{study:.0f} s at that rate ({a['batched']['study_s']:.0f} s in peers.py's run)",
         "throughput.py, peers.py"),
        ("compilation", "< 10 s", compile_s < 10, f"{compile_s:.1f} s", "throughput.py"),
        ("batched vs one call per run", ">= 5x", alone >= 5, f"{alone:.1f}x", "peers.py"),
        ("batched vs DEAP", ">= 100x", deap >= 100, f"{deap:.1f}x", "peers.py"),
    ]
    ceiling = {(c["policy"], c["split"]): c["evaluations_per_s"] * c["step_s"] / c["operators_s"]
               for c in docs["profile_step"]["cases"] if c.get("decode_tile") is not None}
    lines = [
        "## The engine's targets (n = 20, population 300, B = 160, the full GA)", "",
        f"From the sections below ({most} host devices); {sum(r[2] for r in rows)} of "
        f"{len(rows)} targets met. What bounds the rest, from the profile:", "",
        "| target | asked | measured | met | from |", "| --- | ---: | ---: | --- | --- |",
        *[f"| {t} | {asked} | {got} | {'yes' if met else 'no'} | `{script}` |"
          for t, asked, met, got, script in rows], "",
        "- The decode is a loop over the tour's positions (Prins' split: every open route "
        "takes the next point, O(n x points per route) small steps per tour). XLA's CPU "
        "backend runs each step as passes over whole arrays, so the loop carries the state "
        "of every open route of a pass through memory at every step; the cache-sized tiles "
        "(`Config.decode_tile`) made it 1.3-2x faster, but it stays the larger part of a "
        "generation.",
        "- Even with a free decode the operators (tournament, OX crossover, swap mutation, "
        "elitism) cap one device at about "
        f"{ceiling.get(('wait', 'greedy'), float('nan')):,.0f} evaluations/s (profile, "
        "\"without the decode\"), so two devices stay below 2 million with any split.",
        f"- One call per run is {alone:.1f}x slower than the batch, not 5x: a run's "
        "program already vectorises over its population of 300, and CPU cores have little "
        "idle width left for more runs; the batch's gain on CPU is the second core, fewer "
        "calls and fuller tiles. On a GPU the batch is what fills the device.",
        "- What would reach the targets: a decode kernel that keeps each tour's route state "
        "in registers for the whole loop (a fused per-tour loop, e.g. an XLA custom call or "
        "a Pallas kernel on GPU) instead of whole-array passes, and operators fused the "
        "same way; or an accelerator, where the batch fills thousands of lanes. Compilation "
        "is paid once per configuration and batch shape: the command line's persistent "
        "cache skips it on the next run.",
    ]
    return lines


def large_section(doc: dict) -> list[str]:
    """Large generated factories: memetic against OR-Tools and PyVRP at equal time."""
    versions = ", ".join(f"{k} {v}" for k, v in doc["peer_versions"].items())
    lines = [f"## Large generated factories, a budget of {doc['budget_s']:g} s each (policy "
             f"`{doc['policy']}`)", "",
             f"`benchmarks/large.py` on {_machine(doc['machine'])}; {versions}. jaxga: "
             f"memetic, {doc['seeds']} seeds in one call, a time limit of {doc['budget_s']:g} s "
             "of GA run time (compilation apart), checked after each generation, so the run "
             "ends with the generation in which the limit passed (its GA seconds are "
             "shown); the peers get the budget of wall time. Every plan scored by jaxga's "
             "evaluator: cost in yuan (UAVs).", "",
             "| factory | known plan | jaxga best | jaxga worst | OR-Tools fuzzy | PyVRP "
             "| jaxga generations | jaxga GA s | jaxga compile s |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in doc["instances"]:
        for key in ("jaxga", "jaxga_pool"):
            if key not in r:
                continue
            best, worst = _best_and_worst(r[key])
            label = f", pool_steps {r[key].get('pool_steps', 0)}"
            lines.append(
                f"| factory{r['points']}-s{r['seed']}{label} | {_scored(r['known'])} | "
                f"{_scored(best)} | {_scored(worst)} | "
                f"{_scored(r['ortools_fuzzy'] if 'cost' in r['ortools_fuzzy'] else None)} | "
                f"{_scored(r['pyvrp'] if 'cost' in r['pyvrp'] else None)} | "
                f"{_jaxga_timing(r[key])}")
    lines += ["", "`pool_steps`: the steps of route removal by the ejection pool in the jaxga "
              "call (0: none; by default 300 from 100 points on, on routes of at most 32 points: "
              "docs/algorithm.md)"
              + ("; a second row per factory is the same call with "
                 "`jaxga.SearchConfig(pool_steps=...)`" if any("jaxga_pool" in r for r in
                                                                doc["instances"]) else "")
              + "."]
    return lines


def _best_and_worst(jaxga_record: dict) -> tuple[dict, dict]:
    """The best and the worst of the seeds of one jaxga call's record (feasible first)."""
    runs = sorted(jaxga_record["seeds"], key=lambda p: (not p["feasible"], p["cost"]))
    return runs[0], runs[-1]


def _jaxga_timing(j: dict) -> str:
    """The last cells of a row: a jaxga call's generations, GA seconds and compile seconds."""
    return f"{j['generations']} | {j['run_s']:.0f} | {j['compile_s']:.0f} |"


def _fleet_plan(plan: dict | None) -> str:
    """Cost (UAVs by type) of a scored plan of benchmarks/fleets.py; INFEASIBLE marked."""
    if not plan or plan.get("cost") is None:
        return "no plan"
    return (f"{plan['cost']:.2f} ({plan['by_type']})"
            + ("" if plan["feasible"] else f", INFEASIBLE ({plan['violations']})"))


def fleets_section(doc: dict) -> list[str]:
    """Several centres and UAV types: memetic against OR-Tools at equal time."""
    versions = ", ".join(f"{k} {v}" for k, v in doc["peer_versions"].items())
    lines = [f"## Several centres and UAV types, a budget of {doc['budget_s']:g} s each", "",
             f"`benchmarks/fleets.py` on {_machine(doc['machine'])}; {versions}. jaxga: "
             f"memetic, {doc['seeds']} seeds in one call, a time limit of {doc['budget_s']:g} s "
             "of GA run time (compilation apart), no stall stop; OR-Tools: a vehicle per UAV "
             "(its centre, its type's speed, battery and rates, the points' allowed types), "
             "the fuzzy-window model under `flexible`, hard lower bounds under `wait`, the "
             "budget of wall time. Every plan scored by jaxga's evaluator with the UAVs its "
             "planner gave the routes: cost in yuan (UAVs by type).", "",
             "A run's time limit is checked after each generation, generation 0 (the education "
             "of the first population) included, so a run whose generation 0 outlasts the "
             "budget runs longer: its GA seconds are shown.", "",
             "| scenario | points | UAVs (kinds) | policy | known plan | jaxga best | jaxga worst "
             "| OR-Tools | jaxga generations | jaxga GA s | jaxga compile s |",
             "| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in doc["instances"]:
        best, worst = _best_and_worst(r["jaxga"])
        lines.append(
            f"| {r['scenario']} | {r['points']} | {r['uavs']} ({r['kinds']}) | {r['policy']} | "
            f"{_fleet_plan(r.get('known')) if 'known' in r else '-'} | "
            f"{_fleet_plan(best)} | {_fleet_plan(worst)} | {_fleet_plan(r['ortools'])} | "
            f"{_jaxga_timing(r['jaxga'])}")
    return lines


def time_to_target_section(doc: dict) -> list[str]:
    """The paper study until every seed holds the best known plan (report_time_to_target)."""
    return report_time_to_target.section(doc, _machine(doc["machine"]))


SECTIONS = {"time_to_target": time_to_target_section, "variants": variants_section, "throughput": throughput_section,
            "peers": peers_section, "solvers": solvers_section,
            "split_choice": split_choice_section, "astar_scaling": astar_scaling_section,
            "scaling": scaling_section, "profile_step": profile_step_section,
            "large": large_section, "fleets": fleets_section,
            "replan": lambda doc: report_replan.section(doc, _machine(doc["machine"]))}


def section_of(name: str):
    """The function that writes the section of the results file ``name``, or None (a
    Solomon file per cut and budget: ``solomon100-60s``...)."""
    if name.startswith("solomon"):
        return lambda doc: report_solomon.section(doc, _machine(doc["machine"]))
    return SECTIONS.get(name)


def main() -> None:
    lines = ["# Benchmarks", "",
             "Generated by `python benchmarks/report.py` from `benchmarks/results/*.json`; "
             "each section names the script that measured it and the machine it ran on.", ""]
    docs = {doc["name"]: doc for doc in
            (json.loads(path.read_text()) for path in sorted(RESULTS.glob("*.json")))}
    if targets := targets_section(docs):
        lines += targets + [""]
    # The search's quality first, then the engine's speed and the rest.
    for name, doc in sorted(docs.items(), key=lambda item: item[0] != "time_to_target"):
        if section := section_of(name):
            lines += section(doc) + [""]
    OUT.write_text("\n".join(lines))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
