"""Time to target: how long until every seed holds the best known plan, on the paper study.

The paper study on factory20-open (16 settings, one parameter moved at a time,
``jaxga.paper.PAPER_SWEEPS``) with the best known plan of each setting under policies
``wait`` and ``flexible`` (``reference/factory20-open-best-known.json``, most proven
optimal). Per policy and planner:

- ``memetic``, ``hybrid + descent`` (the paper's GA, then the fleet descent) and ``hybrid``
  (the paper's GA alone): one batched ``jaxga.solve`` call of the 16 settings x 10 seeds,
  stopped once every run holds its setting's best known cost (``stop.TargetCost`` per
  setting, rtol 1e-5; each run stops searching once it holds its own) or at the call's time
  cap. The time to target of a setting is the call's wall time (GA run time, after
  compilation) at the end of the generation when the last of its seeds reached the target,
  each generation timed by the progress callback (generation 0 by a call of its own); the 16
  settings share that call, so the times are of the whole study, not of one setting alone.
- ``OR-Tools`` (the fuzzy-window model of ``solvers.py``): one solve per setting, every
  solution it finds scored by jaxga's oracle; its time to target is the first solution within
  1e-5 of the best known cost.

With ``--default-call``, also the study as a user runs it: one batched ``memetic`` call of
the 16 settings x 10 seeds with ``solve``'s default stop (no target; each run stops once its
best has not improved for the default patience, within the cap): its run time, and the
settings whose every seed ends at the best known cost.

For a chart per policy (drawn by ``report.py``), the best plan's cost against wall time on
the base setting: 10 seeds alone in one call per planner (median and range over seeds) and
OR-Tools' trace.
Run: ``python benchmarks/time_to_target.py [--cap SECONDS] [--ortools-limit SECONDS]
[--default-call]``.
"""

from __future__ import annotations

import argparse
import datetime
import json
from pathlib import Path

import jaxga  # first: it sets up the host devices before JAX starts
import numpy as np
from jaxga import stop
from jaxga.evaluate import evaluate_indices
from jaxga.paper import PAPER_SWEEPS
from jaxga.overrides import with_overrides
from jaxga.params import params_from_scenario
from jaxga.sweep import sweep_settings

from common import RESULTS, write_result
from solvers import ortools_plan

SCENARIO = "factory20-open"
REFERENCE = Path(__file__).parent / "reference" / "factory20-open-best-known.json"
POLICIES = ("wait", "flexible")
SEEDS = 10
RTOL = 1e-5
PLANNERS = {  # name: solve options
    # Up to the cap, whatever the default generations and patience.
    "memetic": {"variant": "memetic", "generations": 100_000, "patience": 100_000},
    "hybrid + descent": {"variant": "hybrid", "descend": True},
    "hybrid": {"variant": "hybrid", "descend": False},
}


def setting_key(setting: dict[str, float], base) -> str:
    """The reference file's key of a setting: ``base`` where it moves nothing."""
    (name, value), = setting.items()
    scenario_value = {"speed": float(base.speed), "energy_scale": 1.0,
                      "penalty_scale": 1.0}.get(name)
    if scenario_value is not None and value == scenario_value:
        return "base"
    return f"{name}={value:g}" if name != "speed" else f"{name}={value:.1f}"


def generation_seconds(marks: list[tuple[int, int, float]], run_s: float, first_s: float,
                       length: int) -> np.ndarray:
    """(length,) the call's GA seconds at the end of each generation of its history.

    Args:
        marks: (stage, generations done in it, wall seconds since the call began) after
            each chunk, from the progress callback; a stage's history holds its generation 0
            and the generations it ran. The wall time between two marks is GA time plus the
            host's work (milliseconds a chunk; between fleet-descent stages, the scoring of
            every run's plan too), counted here as GA time of the later mark.
        run_s: the call's GA seconds. first_s: those of generation 0 alone.
        length: entries of the history (generation 0 first).
    """
    ran = {}  # generations each stage ran: its last mark's
    for stage, done, _ in marks:
        ran[stage] = done
    start = {s: sum(ran[t] + 1 for t in ran if t < s) for s in ran}
    index = np.array([0] + [start[s] + g for s, g, _ in marks])
    last = marks[-1][2]
    seconds = np.array([first_s] + [run_s - (last - e) for _, _, e in marks])
    return np.interp(np.arange(length), index, seconds)


def reached_at(best_history: np.ndarray, target: np.ndarray, seconds: np.ndarray
               ) -> list[float | None]:
    """Per setting, the seconds until every seed's best was within RTOL of its target.

    Args:
        best_history: (settings, seeds, G + 1) best penalised cost per generation.
        target: (settings,) yuan. seconds: (G + 1,) GA seconds at the end of each generation.
    """
    hit = best_history <= (target * (1 + RTOL))[:, None, None]
    return [float(seconds[np.argmax(runs, axis=-1).max()]) if runs.any(axis=-1).all()
            else None for runs in hit]


def study(planner: str, policy: str, settings, targets, cap: float) -> dict:
    """One batched call of every setting and seed for one planner and policy. A run stops
    searching once it holds its target (``stop.TargetCost``), so the generations after most
    runs got there are short; generation 0 is timed by a call of its own."""
    marks: list[tuple[int, int, float]] = []
    options = dict(overrides=settings, seeds=SEEDS, policy=policy, **PLANNERS[planner])

    def mark(update):
        marks.append((update.stage, update.generation, update.elapsed_s))

    r = jaxga.solve(SCENARIO, stop=stop.TargetCost(targets[:, None]) | stop.MaxRuntime(cap),
                    progress=mark, **options)
    first = jaxga.solve(SCENARIO, **{**options, "generations": 0, "descend": False})
    cost = r.cost
    times = reached_at(r.best_history, targets,
                       generation_seconds(marks, r.run_s, first.run_s, r.best_history.shape[-1]))
    print(f"{policy:8} {planner:17} run {r.run_s:6.1f} s, compile {r.compile_s:5.1f} s, "
          f"settings at target {sum(t is not None for t in times)}/{len(times)}")
    return {"run_s": r.run_s, "compile_s": r.compile_s, "generations_done": r.generations_done,
            "time_to_target_s": times,
            "at_target": (cost <= targets[:, None] * (1 + RTOL)).sum(axis=1).tolist(),
            "best_cost": cost.min(axis=1).tolist(), "mean_cost": cost.mean(axis=1).tolist()}


def default_call(policy: str, settings, targets, cap: float) -> dict:
    """One plain ``memetic`` call of every setting and seed with solve's default stop (no
    target), within ``cap`` GA seconds: its times, and per setting the seeds at the target."""
    r = jaxga.solve(SCENARIO, overrides=settings, seeds=SEEDS, policy=policy, variant="memetic",
                    time_limit=cap)
    at = (r.cost <= targets[:, None] * (1 + RTOL)).sum(axis=1)
    print(f"{policy:8} {'default call':17} run {r.run_s:6.1f} s, compile {r.compile_s:5.1f} s, "
          f"settings with every seed at target {int((at == SEEDS).sum())}/{len(at)}")
    return {"run_s": r.run_s, "compile_s": r.compile_s, "generations_done": r.generations_done,
            "at_target": at.tolist(), "best_cost": r.cost.min(axis=1).tolist(),
            "mean_cost": r.cost.mean(axis=1).tolist(),
            "date": datetime.date.today().isoformat()}


def ortools_times(policy: str, settings, targets, limit: float, scenario, fm) -> dict:
    """OR-Tools per setting: time to the target and its best plan, scored by the oracle."""
    base = params_from_scenario(scenario)
    times, best = [], []
    for setting, target in zip(settings, targets):
        p = with_overrides(base, setting)
        trace: list = []
        ortools_plan(fm.distances, p, limit, fuzzy=policy == "flexible", trace=trace)
        scored = [(t, evaluate_indices(fm.distances, p, routes, policy=policy,
                                       ids=scenario.node_ids)) for t, routes in trace]
        costs = [(t, plan.cost) for t, plan in scored if plan.feasible]
        best.append(min((c for _, c in costs), default=None))
        times.append(next((t for t, c in costs if c <= target * (1 + RTOL)), None))
    print(f"{policy:8} {'OR-Tools':17} settings at target "
          f"{sum(t is not None for t in times)}/{len(times)} within {limit:g} s each")
    return {"time_to_target_s": times, "best_cost": best, "time_limit_s": limit}


def convergence(policy: str, target: float, cap: float, limit: float, scenario, fm,
                planners: list[str]) -> dict:
    """Best cost against wall time on the base setting: per planner, 10 seeds in one call."""
    curves = {}
    for planner in planners:
        r = jaxga.solve(scenario, seeds=SEEDS, policy=policy, flight_map=fm,
                        stop=stop.MaxRuntime(cap), **PLANNERS[planner])
        history = np.where(r.best_history < 1e4, r.best_history, np.nan)  # feasible only
        seconds = np.arange(1, history.shape[-1] + 1) * r.run_s / history.shape[-1]
        curves[planner] = {"seconds": seconds.tolist(), "median": np.nanmedian(history, 0).tolist(),
                           "low": np.nanmin(history, 0).tolist(),
                           "high": np.nanmax(history, 0).tolist()}
    trace: list = []
    p = params_from_scenario(scenario)
    ortools_plan(fm.distances, p, limit, fuzzy=policy == "flexible", trace=trace)
    points = [(t, evaluate_indices(fm.distances, p, routes, policy=policy, ids=scenario.node_ids))
              for t, routes in trace]
    points = [(t, plan.cost) for t, plan in points if plan.feasible]
    curves["OR-Tools"] = {"seconds": [t for t, _ in points],
                          "best": np.minimum.accumulate([c for _, c in points]).tolist()}
    return {"target": target, "curves": curves}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cap", type=float, default=300.0,
                        help="GA seconds at most per batched call (default 300)")
    parser.add_argument("--ortools-limit", type=float, default=10.0,
                        help="OR-Tools seconds per setting (default 10)")
    parser.add_argument("--chart-cap", type=float, default=60.0,
                        help="GA seconds at most per call of the convergence chart (default 60)")
    parser.add_argument("--planners", default=",".join(PLANNERS))
    parser.add_argument("--settings", default="",
                        help="only these settings, by key (e.g. base,speed=1.5; default all)")
    parser.add_argument("--policies", default=",".join(POLICIES))
    parser.add_argument("--default-call", action="store_true",
                        help="also time the study in one memetic call with solve's default "
                             "stop (no target), within --cap")
    args = parser.parse_args()
    scenario = jaxga.load_scenario(SCENARIO)
    fm = jaxga.flight_map(scenario)
    base = params_from_scenario(scenario)
    reference = json.loads(REFERENCE.read_text())["policies"]
    settings = sweep_settings({k: v[1] for k, v in PAPER_SWEEPS.items()}, "one-at-a-time", None)
    keys = [setting_key(s, base) for s in settings]
    if args.settings:
        chosen = [k for k, key in enumerate(keys) if key in args.settings.split(",")]
        settings, keys = [settings[k] for k in chosen], [keys[k] for k in chosen]
    earlier = RESULTS / "time_to_target.json"
    earlier_doc = json.loads(earlier.read_text()) if earlier.is_file() else {"policies": {}}
    kept = earlier_doc["policies"]
    for data in kept.values():  # each row keeps the date it was measured on
        for row in data["planners"].values():
            row.setdefault("date", earlier_doc["date"])
    out = {"scenario": SCENARIO, "seeds": SEEDS, "rtol": RTOL,
           "policies": kept}  # a policy measured before is kept
    for policy in args.policies.split(","):
        targets = np.array([reference[policy][k]["cost"] for k in keys])
        # Planners measured before on the same settings are kept beside the new ones.
        before = kept.get(policy, {})
        same = before.get("settings") == keys
        rows = dict(before["planners"]) if same else {}
        today = datetime.date.today().isoformat()
        rows.update({planner: {**study(planner, policy, settings, targets, args.cap),
                               "date": today} for planner in args.planners.split(",")})
        rows["OR-Tools"] = {**ortools_times(policy, settings, targets, args.ortools_limit,
                                            scenario, fm), "date": today}
        curves = convergence(policy, float(reference[policy]["base"]["cost"]), args.chart_cap,
                             args.ortools_limit, scenario, fm, args.planners.split(","))
        if same:
            curves["curves"] = {**before["convergence"]["curves"], **curves["curves"]}
        plain = (default_call(policy, settings, targets, args.cap) if args.default_call
                 else before.get("default_call") if same else None)
        out["policies"][policy] = {"settings": keys, "targets": targets.tolist(), "cap_s": args.cap,
                                   "chart_cap_s": args.chart_cap, "planners": rows,
                                   "convergence": curves,
                                   **({"default_call": plain} if plain else {})}
    print(write_result("time_to_target", out))


if __name__ == "__main__":
    main()
