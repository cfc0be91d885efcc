"""solve() and repeat(): a request -> one batched, compiled call per GA stage -> a Result.

Every run has its own PRNG key, derived from its seed alone (``fold_in(key(0), seed)``), and
its own numeric parameters, so a run's result never depends on the batch it sits in. The
batch is compiled once per static :class:`~jaxga.params.Config` and set of array shapes; new
parameter values of the same shapes reuse the compiled program (see :mod:`jaxga.batch`).
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from . import request as requests
from .distances import FlightMap, flight_map as scenario_flight_map
from .batch import Batch, Stage
from .descent import run_stages
from .diagnose import route_points_bound
from .errors import JaxgaError, ParameterError
from .evaluate import evaluate_routes
from .ga.decode import routes_of, tile_size
from .overrides import WEIGHT_LIMIT
from .params import Config, GAParams, Params, variant_ga_params
from .penalty import violation_weight
from .plan import Plan
from .progress import Progress
from .request import DESCENT_ATTEMPTS, Settings
from .result import Result
from .scenario import Scenario
from .scenario_io import load_scenario
from .search.config import SearchConfig
from .stop import Criterion, from_options

BASE_SEED = 0
# The bound on points per route is rounded up to a multiple of this, so that a sweep's
# nearby parameter values (which move the bound by a point or two) share one program.
ROUTE_POINTS_STEP = 8
# Memetic runs advanced together per device on CPU (Config.run_tile): the local search's loop
# runs, vmapped, until its slowest lane is done, so one run's children at a time (16 lanes)
# beat all of a device's runs at once (docs/algorithm.md, "How the batch runs on CPU").
RUN_TILE = 1


def run_key(seed: int) -> jax.Array:
    """The PRNG key of the run with this seed."""
    return jax.random.fold_in(jax.random.key(BASE_SEED), seed)


def solve(scenario: Scenario | str, *, variant: str = "memetic", seeds: int | Sequence[int] = 1,
          seed_start: int = 0, overrides: Settings = None, population: int | None = None,
          generations: int | None = None, split: str = "optimal", policy: str | None = None,
          tournament: int = 2, generation_gap: float = 0.9, nnc_share: float = 0.1,
          ga_params: GAParams | None = None, flight_map: FlightMap | None = None,
          initial=None, time_limit: float | None = None, patience: int | None = None,
          stop: Criterion | None = None, descend: bool = True,
          descent_attempts: int = DESCENT_ATTEMPTS, chunk: int | None = None,
          progress: Callable[[Progress], None] | None = None,
          checkpoint: str | Path | None = None, resume: bool = False,
          search: SearchConfig | None = None, params: Settings = None) -> Result:
    """Run the GA for every (parameter setting, seed) in one batched call.

    Args:
        scenario: a :class:`Scenario`, or a scenario path or shipped name.
        variant: ``memetic`` (the default: the hybrid GA whose children are improved by
            local search; docs/algorithm.md), or the paper's ``hybrid``, ``aga`` or ``sga``
            (its Table 5).
        seeds: a number of seeds (``seed_start .. seed_start + seeds - 1``) or a list.
        seed_start: first seed when ``seeds`` is a number.
        overrides: parameter overrides (names: :data:`jaxga.overrides.OVERRIDE_NAMES`; with
            several UAV types, ``NAME@TYPE`` for :data:`jaxga.overrides.TYPE_OVERRIDES`): a
            mapping of numbers or arrays that broadcast together, or a list of override
            mappings, one per setting (see :func:`jaxga.request.settings_list`).
        population: individuals per run (default: 300, the paper's NIND; ``memetic``: its
            ``search.population``).
        generations: generations per GA stage (default: 200, the paper's MAXGEN;
            ``memetic``: 50).
        split: ``optimal`` or ``greedy``.
        policy: timing policy (default: the scenario's).
        tournament, generation_gap, nnc_share: see :class:`~jaxga.params.Config`.
        ga_params: GA rates and NNC weights (default: the paper's for ``variant``; when given,
            it decides the variant's behaviour and ``variant`` only labels the result).
        flight_map: precomputed distances (default: computed or read from the cache).
        initial: a warm start: a :class:`~jaxga.plan.Plan`, a route set (routes of point ids)
            or a list of those; each plan's giant tour replaces one random individual of
            every run's initial population (first stage).
        time_limit: stop after the chunk during which this many seconds of GA have passed
            (``stop.MaxRuntime``).
        patience: stop each run once its best has not improved for this many generations,
            and a stage once every run has (``stop.NoImprovement``; default: none,
            ``memetic``: 10; give ``generations`` or more to run them all).
        stop: further stopping criteria (:mod:`jaxga.stop`, e.g. ``TargetCost(302.2325) |
            MaxRuntime(60)``), checked after every chunk; a run that holds its target cost
            stops searching at that generation, the others going on.
        descend: fleet descent (:mod:`jaxga.descent`) for the paper's variants: after the
            GA, runs whose best plan is feasible with K UAVs try again with the fleet capped
            at K - 1, while it pays. Off: the paper's GA alone. ``memetic`` needs none (its
            moves empty routes), so it ignores this.
        descent_attempts: capped stages in a row that may find no better plan before a
            run stops descending.
        chunk: generations per compiled call; checks, progress and stops happen between
            chunks. It changes no plan, except where a time limit or ``FirstFeasible`` ends
            the call (runs stop at their target or patience at a generation). Default: 1
            for ``memetic`` (a generation educates a batch of children), 10 for the paper's
            variants.
        progress: called with a :class:`~jaxga.progress.Progress` record (stage, generations
            done and planned in it, best penalised cost so far, runs, elapsed seconds) after
            each chunk of each stage.
        checkpoint: a ``.npz`` file rewritten after every chunk with all this call needs to
            go on after an interruption (see :mod:`jaxga.checkpoint`).
        resume: go on from ``checkpoint`` when it exists (it must come from the same
            scenario, parameters, seeds and GA options): nothing finished is computed again
            and the results equal an uninterrupted run's.
        search: the memetic variant's options (:class:`~jaxga.search.config.SearchConfig`;
            default: its defaults).
        params: the former name of ``overrides`` (deprecated).

    Returns:
        A :class:`Result` whose arrays have shape ``settings_shape + (number of seeds,)``.

    Examples:
        >>> r = solve("factory20-open", seeds=2, variant="hybrid", population=20, generations=4,
        ...           overrides={"speed": [0.8, 3.0]})
        >>> r.batch_shape
        (2, 2)
    """
    started = time.perf_counter()
    if params is not None:
        if overrides is not None:
            raise JaxgaError("params: give overrides only (params is its former name)")
        warnings.warn("solve(params=...) is now solve(overrides=...)", DeprecationWarning,
                      stacklevel=2)
        overrides = params
    if isinstance(scenario, str):
        scenario = load_scenario(scenario)
    patience = requests.default_patience(variant, patience)
    chunk = requests.default_chunk(variant, chunk)
    checked = requests.check(
        scenario, variant=variant, seeds=seeds, seed_start=seed_start, overrides=overrides,
        population=population, generations=generations, split=split, policy=policy,
        tournament=tournament, generation_gap=generation_gap, nnc_share=nnc_share,
        time_limit=time_limit, patience=patience, descent_attempts=descent_attempts,
        chunk=chunk, stop=stop, search=search)
    warm_plans, warm_tours = requests.warm_start(scenario, initial)
    if len(warm_tours) > checked.config.population:
        raise JaxgaError(f"initial: {len(warm_tours)} plans do not fit a population of "
                         f"{checked.config.population}")
    fm = flight_map if flight_map is not None else scenario_flight_map(scenario)
    _check_float32_range(checked.settings, checked.run_params, fm.distances)
    per_run = [p for p in checked.run_params for _ in checked.seeds]
    config = _tuned(checked.config, checked.run_params, fm.distances, len(per_run),
                    scenario.n)
    checked = checked._replace(config=dataclasses.replace(
        checked.config, search=config.search))  # the record holds the resolved search
    ga = ga_params if ga_params is not None else variant_ga_params(variant)
    criterion = from_options(time_limit, patience, stop)
    request = requests.record(scenario, checked, ga, overrides, warm_plans, {
        "variant": variant, "split": split, "tournament": tournament,
        "generation_gap": generation_gap, "nnc_share": nnc_share, "descend": descend, "descent_attempts": descent_attempts,
        "patience": patience, "time_limit": time_limit, "chunk": chunk}, criterion)
    batch = Batch.build(fm, config, ga, warm_tours,
                        checked.settings_shape + (len(checked.seeds),), chunk)
    keys = jax.vmap(run_key)(jnp.asarray(np.tile(checked.seeds, len(checked.run_params))
                                         .astype(np.uint32)))

    def score(stage: Stage) -> list[Plan]:
        return [evaluate_routes(scenario, fm.distances, p, routes_of(t, s), policy=config.policy)
                for t, s, p in zip(stage.tour, stage.starts, per_run)]

    def reporter(stage: int):
        if progress is None:
            return None
        return lambda done, total, best: progress(Progress(
            stage=stage, generation=done, generations=total, best_cost=best, runs=len(per_run),
            elapsed_s=time.perf_counter() - started))

    stages, plans = run_stages(
        batch, keys, per_run,
        attempts=descent_attempts if descend and config.search is None else 0,
        stop=criterion, score=score, progress=reporter,
        checkpoint=checkpoint, identity=requests.identity(request, chunk), resume=resume)
    return _result(scenario, fm, config, variant, checked, per_run, stages, plans, request,
                   batch)


def _tuned(config: Config, run_params: list[Params], distances, runs: int, n: int) -> Config:
    """``config`` with its layout choices: the bound on points per feasible route that the
    batteries, windows and capacities imply, rounded up to a multiple of :data:`ROUTE_POINTS_STEP` (when
    it binds), and on CPU the decode tile and the memetic run tile. None changes a feasible plan's cost; the bound
    removes only routes that break a window, a battery or the capacity from the search, so a run whose
    best plan is infeasible may end elsewhere. The memetic search's defaults that depend on the
    routes' length are resolved by it (:meth:`~jaxga.search.config.SearchConfig.for_problem`)."""
    # (the bound models one UAV type from node 0: none for several centres or types)
    longest = (n if run_params[0].vehicles is not None else
               max(route_points_bound(p, distances) for p in run_params))
    longest = -(-longest // ROUTE_POINTS_STEP) * ROUTE_POINTS_STEP
    if longest < n and longest * config.max_routes >= n:
        config = dataclasses.replace(config, max_route_points=longest)
    if config.search is not None:  # its defaults resolved for the routes' length
        config = dataclasses.replace(config, search=config.search.for_problem(
            n, config.search.slots(n, config.max_route_points)))
    if jax.default_backend() == "cpu":
        per_device = -(-runs // jax.device_count())
        config = dataclasses.replace(config, decode_tile=tile_size(config, n, per_device),
                                     run_tile=None if config.search is None else RUN_TILE)
    return config


def _result(scenario, fm, config, variant, checked, per_run, stages: list[Stage],
            plans: list[Plan], request, batch: Batch) -> Result:
    """The Result of the finished stages (histories joined, arrays in the batch shape)."""
    stage = stages[-1]
    history = np.concatenate([s.best_history for s in stages], axis=1)
    broken = ~np.isfinite(history).all(axis=1)
    if broken.any():
        setting = checked.settings[int(np.argmax(broken)) // len(checked.seeds)]
        raise ParameterError(
            f"parameters {setting or '(the scenario)'}: the float32 engine overflowed (costs "
            "beyond 3.4e38 yuan); use smaller costs or penalties, or a higher speed")
    batch_shape = checked.settings_shape + (len(checked.seeds),)
    arrays = {
        "tour": stage.tour, "starts": stage.starts, "cost": stage.cost,
        "best_history": np.minimum.accumulate(history, axis=1),
        "mean_history": np.concatenate([s.mean_history for s in stages], axis=1),
    }
    arrays = {k: v.reshape(batch_shape + v.shape[1:]) for k, v in arrays.items()}
    return Result(scenario=scenario, flight_map=fm, config=config, variant=variant,
                  seeds=checked.seeds, settings_shape=checked.settings_shape,
                  settings=checked.settings, params=per_run, tours=arrays["tour"],
                  starts=arrays["starts"], fitness=arrays["cost"],
                  best_history=arrays["best_history"], mean_history=arrays["mean_history"],
                  plans=plans, stages=len(stages), request=request,
                  memory_bytes=batch.memory_bytes, compile_s=batch.compile_s,
                  run_s=sum(s.run_s for s in stages))


def _check_float32_range(settings, run_params: list[Params], distances) -> None:
    """Refuse a setting whose infeasibility weight would overflow the float32 engine."""
    for setting, p in zip(settings, run_params):
        weight = violation_weight(np, distances, p)
        if not weight <= WEIGHT_LIMIT:
            raise ParameterError(
                f"parameters {setting or '(the scenario)'}: penalties of infeasible plans would "
                f"reach {weight:.3g} yuan per violation, beyond the float32 engine's range "
                f"(at most {WEIGHT_LIMIT:g}); use smaller costs or penalties, or a higher speed")


def repeat(request: Mapping[str, Any], **options) -> Result:
    """Run again the :func:`solve` call that ``request`` (a result's ``request``, as in its
    JSON documents) records; with the same library version, the results are identical
    (unless a time limit stopped the original run). ``options`` are passed on (progress,
    checkpoint, flight_map...).

    Raises:
        JaxgaError: the record is incomplete, or the scenario changed since the run.
    """
    return solve(requests.read_recorded(request), **{**requests.arguments_of(request), **options})
