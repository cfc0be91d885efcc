"""The paper study four ways: jaxga batched, jaxga one run at a time, plain NumPy, DEAP.

The study: the 16 settings of the paper's Tables 6-9 (``jaxga.paper.PAPER_SWEEPS``, one at a
time) x 10 seeds on factory20-open, policy ``wait``, the ``hybrid`` variant, optimal split,
population 300 x 200 generations, the paper's GA alone (jaxga's fleet descent off, as the
peers have none). Measured in one process:

(a) the 160 runs as one ``jaxga.sweep`` call (every run timed);
(b) the same runs one ``jaxga.solve(seeds=[seed], overrides=setting)`` call each, through the one
    compiled B = 1 program (compile reported apart), for the first ``--alone-runs`` runs;
(c) the same GA in plain NumPy (:mod:`numpy_ga`) for the first ``--numpy-runs`` runs;
(d) the same GA in DEAP (:mod:`deap_ga`) for the first ``--deap-runs`` runs.

"The first R runs" are taken seed-major (seed 0 of every setting, then seed 1, ...). A
per-run wall time is the mean over the runs timed; the study's time is extrapolated from it
(160 x the mean) for (b)-(d) and marked so. Before timing, the NumPy split is checked against
jaxga's oracle and against the GA's own fitness (asserted). The peers seed their own
generators, so their costs compare with jaxga's as distributions, not run for run.
Run: ``python benchmarks/peers.py [--alone-runs R] [--numpy-runs R] [--deap-runs R]``.
"""

from __future__ import annotations

import argparse
import os
import time
from importlib.metadata import version

import jaxga  # first: it sets up the host devices before JAX starts
import jax
import numpy as np
from jaxga.evaluate import evaluate_indices, penalised_cost
from jaxga.paper import PAPER_SWEEPS
from jaxga.overrides import with_overrides
from jaxga.params import Config, params_from_scenario
from jaxga.sweep import sweep_settings

import deap_ga
import numpy_ga
from common import write_result

SCENARIO = "factory20-open"
SEEDS = 10
POPULATION, GENERATIONS = 300, 200
# Tours decoded by one jaxga run: the initial population, then the offspring of each generation.
EVALUATIONS = POPULATION + GENERATIONS * Config(population=POPULATION).offspring


def study_runs(settings: list[dict], seeds: int) -> list[tuple[int, int]]:
    """(setting index, seed) of every run of the study, seed-major."""
    return [(k, seed) for seed in range(seeds) for k in range(len(settings))]


def problems(scenario, distances: np.ndarray, settings: list[dict]) -> list[numpy_ga.Problem]:
    """The :class:`numpy_ga.Problem` of each setting."""
    base = params_from_scenario(scenario)
    return [numpy_ga.make_problem(distances, with_overrides(base, s)) for s in settings]


def check_split(scenario, fm, settings, result) -> dict:
    """Assert that the NumPy split equals jaxga on every run's best tour and on random tours.

    On each best tour of the batched result, :func:`numpy_ga.split_tour` must give the GA's own
    float32 fitness (relative 1e-5); on those and on 20 random tours per setting (mostly
    infeasible), it and :func:`numpy_ga.split_costs` must equal jaxga's float64 oracle of the
    routes it decodes to (relative 1e-9).

    Returns:
        The number of tours checked and the largest relative differences.
    """
    rng = np.random.default_rng(0)
    base = params_from_scenario(scenario)
    tours = result.tours.reshape(len(settings), -1, scenario.n)
    fitness = result.fitness.reshape(len(settings), -1)
    worst_oracle = worst_ga = 0.0
    checked = 0
    for k, setting in enumerate(settings):
        params = with_overrides(base, setting)
        pr = numpy_ga.make_problem(fm.distances, params)
        random_tours = np.asarray([rng.permutation(scenario.n) for _ in range(20)])
        candidates = np.concatenate([tours[k], random_tours])
        vectorised = numpy_ga.split_costs(candidates, pr)
        for index, tour in enumerate(candidates):
            cost, routes = numpy_ga.split_tour(tour, pr)
            plan = evaluate_indices(fm.distances, params, routes, policy="wait",
                                    ids=scenario.node_ids)
            oracle = penalised_cost(plan, fm.distances, params)
            worst_oracle = max(worst_oracle, abs(cost - oracle) / oracle,
                               abs(vectorised[index] - oracle) / oracle)
            if index < len(tours[k]):
                worst_ga = max(worst_ga, abs(cost - fitness[k, index]) / cost)
            checked += 1
    assert worst_oracle < 1e-9, f"NumPy split differs from the oracle by {worst_oracle:.2e}"
    assert worst_ga < 1e-5, f"NumPy split differs from jaxga's fitness by {worst_ga:.2e}"
    return {"tours": checked, "max_rel_diff_oracle": float(worst_oracle),
            "max_rel_diff_jaxga_fitness": float(worst_ga)}


def summary(costs, feasible, uavs) -> dict:
    """Best, mean and worst cost (yuan), feasible runs and UAV counts of a list of runs."""
    counts: dict[str, int] = {}
    for u in uavs:
        counts[str(int(u))] = counts.get(str(int(u)), 0) + 1
    return {"best_cost": float(np.min(costs)), "mean_cost": float(np.mean(costs)),
            "worst_cost": float(np.max(costs)), "feasible": int(np.sum(feasible)),
            "uavs": dict(sorted(counts.items()))}


def timed(per_run_s: list[float], evaluations: list[int], runs: int) -> dict:
    """Mean wall seconds per run, evaluations per second, and the study's time (``runs`` x
    the mean)."""
    mean = float(np.mean(per_run_s))
    return {"per_run_s": mean,
            "evaluations_per_s": float(np.sum(evaluations) / np.sum(per_run_s)),
            "study_s": mean * runs, "timed_runs": len(per_run_s),
            "extrapolated": len(per_run_s) < runs}


def batched(scenario, fm, values) -> tuple[dict, object]:
    """(a): the whole study as one sweep call; returns its record and the Result."""
    clock = time.perf_counter()
    r = jaxga.sweep(scenario, values, seeds=SEEDS, population=POPULATION,
                    generations=GENERATIONS, variant="hybrid", descend=False,
                    flight_map=fm).result
    wall = time.perf_counter() - clock - r.compile_s
    runs = [(k, seed) for k in range(r.batch_shape[0]) for seed in range(r.batch_shape[1])]
    return {"compile_s": r.compile_s, "ga_run_s": r.run_s,
            **timed([wall / len(runs)] * len(runs), [EVALUATIONS] * len(runs), len(runs)),
            **outcome(r.plans, runs)}, r


def one_by_one(scenario, fm, settings, runs, result) -> dict:
    """(b): the given runs of the study, one solve call each (the first compiles); also
    counts the runs whose best tour equals the batched run's."""
    per_run, compile_s, plans, same = [], 0.0, [], 0
    for k, seed in runs:
        clock = time.perf_counter()
        r = jaxga.solve(scenario, seeds=[seed], overrides=settings[k], population=POPULATION,
                        generations=GENERATIONS, variant="hybrid", descend=False, flight_map=fm)
        per_run.append(time.perf_counter() - clock - r.compile_s)
        compile_s += r.compile_s
        plans.append(r.plans[0])
        same += bool(np.array_equal(r.tours[0], result.tours[k, seed]))
        print(f"one by one: setting {k} seed {seed}: {per_run[-1]:.2f} s", flush=True)
    return {"compile_s": compile_s,
            **timed(per_run, [EVALUATIONS] * len(runs), result.cost.size),
            **outcome(plans, runs), "same_best_tour_as_batched": same}


def peer(module, prs, scenario, fm, settings, runs, total: int) -> dict:
    """(c) or (d): the given runs of the study with a peer GA module (``numpy_ga`` or
    ``deap_ga``); each best plan is scored by jaxga's oracle."""
    base = params_from_scenario(scenario)
    per_run, evaluations, plans = [], [], []
    for k, seed in runs:
        clock = time.perf_counter()
        out = module.run(prs[k], seed, population=POPULATION, generations=GENERATIONS)
        per_run.append(time.perf_counter() - clock)
        evaluations.append(out.evaluations)
        plans.append(evaluate_indices(fm.distances, with_overrides(base, settings[k]),
                                      out.routes, policy="wait", ids=scenario.node_ids))
        print(f"{module.__name__}: setting {k} seed {seed}: {per_run[-1]:.2f} s, cost "
              f"{plans[-1].cost:.2f}", flush=True)
    return {**timed(per_run, evaluations, total), "evaluations": evaluations,
            **outcome(plans, runs)}


def outcome(plans, runs) -> dict:
    """The runs and their best plans' cost, UAVs and feasibility."""
    return {"runs": [list(run) for run in runs], "cost": [p.cost for p in plans],
            "uavs": [p.uavs for p in plans], "feasible": [p.feasible for p in plans]}


def quality(record: dict, result) -> dict:
    """Summary of a record's runs, of jaxga batched's runs in the same (setting, seed) slots,
    and how many runs cost less than, the same as (within 0.01 yuan) or more than those."""
    slots = [tuple(run) for run in record["runs"]]
    reference = [float(result.cost[k, s]) for k, s in slots]
    gaps = np.asarray(record["cost"]) - np.asarray(reference)
    return {"own": summary(record["cost"], record["feasible"], record["uavs"]),
            "jaxga_same_slots": summary(reference, [result.feasible[k, s] for k, s in slots],
                                        [result.uavs[k, s] for k, s in slots]),
            "vs_jaxga": {"cheaper": int((gaps < -0.01).sum()),
                         "tie": int((np.abs(gaps) <= 0.01).sum()),
                         "dearer": int((gaps > 0.01).sum())}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--alone-runs", type=int, default=32)
    parser.add_argument("--numpy-runs", type=int, default=16)
    parser.add_argument("--deap-runs", type=int, default=4)
    args = parser.parse_args()
    scenario = jaxga.load_scenario(SCENARIO)
    fm = jaxga.flight_map(scenario)
    values = {name: spec[1] for name, spec in PAPER_SWEEPS.items()}
    settings = sweep_settings(values)
    runs = study_runs(settings, SEEDS)
    total = len(runs)

    record_a, result = batched(scenario, fm, values)
    print(f"batched: {record_a['study_s']:.1f} s for {total} runs, compile "
          f"{record_a['compile_s']:.1f} s", flush=True)
    check = check_split(scenario, fm, settings, result)
    prs = problems(scenario, fm.distances, settings)
    approaches = {
        "batched": record_a,
        "one_by_one": one_by_one(scenario, fm, settings, runs[:args.alone_runs], result),
        "numpy": peer(numpy_ga, prs, scenario, fm, settings, runs[:args.numpy_runs], total),
        "deap": peer(deap_ga, prs, scenario, fm, settings, runs[:args.deap_runs], total),
    }
    for record in approaches.values():
        record["quality"] = quality(record, result)
    per_setting = [summary(result.cost[k], result.feasible[k], result.uavs[k])
                   for k in range(len(settings))]
    path = write_result("peers", {
        "scenario": SCENARIO, "policy": "wait", "variant": "hybrid", "split": "optimal",
        "descend": False,
        "population": POPULATION, "generations": GENERATIONS, "seeds": SEEDS,
        "settings": settings, "runs": total,
        "evaluations_per_run": EVALUATIONS,
        "jaxga_devices": jax.local_device_count(),
        "load_average": os.getloadavg(),
        "peer_versions": {"deap": version("deap"), "numpy": version("numpy")},
        "split_check": check, "approaches": approaches, "batched_per_setting": per_setting,
    })
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
