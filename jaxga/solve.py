"""solve(): seeds x parameter settings -> one jit-compiled, vmapped GA call -> Result (SPEC 6, 7).

Every run has its own PRNG key, derived from its seed alone (``fold_in(key(0), seed)``), and
its own numeric parameters, so a run's result never depends on the batch it sits in. The
batch is compiled once per static :class:`~jaxga.params.Config` and set of array shapes; new
parameter values of the same shapes reuse the compiled program.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from . import __version__
from .distances import FlightMap, flight_map as scenario_flight_map
from .errors import JaxgaError, ParameterError
from .evaluate import evaluate_indices
from .ga.decode import routes_of, tile_size
from .ga.engine import GAState, advance, best_so_far, init
from .ga.instance import make_instance
from .params import (
    WEIGHT_LIMIT, Config, GAParams, Params, params_from_scenario, variant_ga_params,
    with_overrides,
)
from .penalty import violation_weight
from . import checkpoint as checkpoint_io
from ._processes import agreed_seconds, fetch, put
from .checkpoint import fingerprint
from .diagnose import fleet_lower_bound, route_points_bound
from .memory import check_fits, program_bytes
from .plan import Plan
from .scenario import Scenario
from .scenario_io import load_scenario, shipped_scenarios

BASE_SEED = 0
MAX_SEED = 2**32 - 1
DEFAULT_CHUNK = 10
DESCENT_ATTEMPTS = 3
_compiled_programs: dict[Any, Any] = {}
_lowerings = 0


def lowering_count() -> int:
    """How many batched GA programs this process has traced and compiled."""
    return _lowerings


def run_key(seed: int) -> jax.Array:
    """The PRNG key of the run with this seed."""
    return jax.random.fold_in(jax.random.key(BASE_SEED), seed)


def _start_batch(keys, distances, params, ga, config: Config):
    def one(key, p):
        inst = make_instance(distances, p)
        state = init(key, inst, ga, config)
        return state, (state.cost.min(), state.cost.mean(), *best_so_far(state, inst, config))

    return jax.vmap(one)(keys, params)


def _advance_batch(state, done, distances, params, ga, config: Config, length: int):
    return jax.vmap(lambda s, p: advance(s, done, make_instance(distances, p), ga, config, length),
                    in_axes=(0, 0))(state, params)


def _program(function, static: dict, args):
    """``function`` compiled for these static arguments and argument shapes, on first use;
    with the bytes it needs on all local devices."""
    global _lowerings
    signature = (function.__name__, tuple(sorted(static.items())), jax.tree.structure(args),
                 tuple((x.shape, str(x.dtype)) for x in jax.tree.leaves(args)))
    if signature not in _compiled_programs:
        _lowerings += 1
        jitted = jax.jit(function, static_argnames=tuple(static))
        compiled = jitted.lower(*args, **static).compile()
        _compiled_programs[signature] = compiled, program_bytes(compiled, jax.local_device_count())
    return _compiled_programs[signature]


Settings = Mapping[str, Any] | Sequence[Mapping[str, float]] | None


def settings_list(params: Settings) -> tuple[tuple[int, ...], list[dict[str, float]]]:
    """The parameter settings of a batch, as (settings shape, one override dict per setting in
    C order).

    ``params`` is either a mapping of names to numbers or arrays, broadcast together (shape:
    the broadcast shape), or a sequence of override mappings, one per setting (shape (S,));
    a setting leaves every parameter it does not name at the scenario's value.
    """
    if params is None:
        return (), [{}]
    if isinstance(params, Mapping):
        arrays = {}
        for name, value in params.items():
            try:
                arrays[name] = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise ParameterError(f"parameter {name!r}: expected numbers (got {value!r})") from None
        try:
            shape = np.broadcast_shapes(*(a.shape for a in arrays.values())) if arrays else ()
        except ValueError:
            shapes = ", ".join(f"{k}: {a.shape}" for k, a in arrays.items())
            raise ParameterError(f"parameters: value shapes do not broadcast ({shapes})") from None
        arrays = {k: np.broadcast_to(a, shape) for k, a in arrays.items()}
        return shape, [{k: float(a[i]) for k, a in arrays.items()} for i in np.ndindex(shape)]
    settings = [dict(s) for s in params]
    if not settings:
        raise ParameterError("parameters: the list of settings is empty")
    return (len(settings),), settings


def _layout(count: int):
    """(padded batch size, sharding of the run axis, replicated sharding) over the devices
    of every process (see :mod:`jaxga._processes`); None shardings on a single device."""
    devices = jax.devices()
    if len(devices) == 1:
        return count, None, None
    mesh = jax.sharding.Mesh(np.array(devices), ("runs",))
    padded = -(-count // len(devices)) * len(devices)
    return (padded, jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("runs")),
            jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec()))


def _seed_list(seeds: int | Sequence[int], seed_start: int) -> np.ndarray:
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        if seeds < 1:
            raise JaxgaError(f"seeds: must be at least 1 (got {seeds!r})")
        values = np.arange(seed_start, seed_start + int(seeds))
    else:
        values = np.asarray(list(seeds))
        if values.ndim != 1 or len(values) == 0 or not np.issubdtype(values.dtype, np.integer):
            raise JaxgaError(f"seeds: expected a count or a list of whole numbers (got {seeds!r})")
    values = values.astype(np.int64)
    outside = values[(values < 0) | (values > MAX_SEED)]
    if outside.size:
        raise JaxgaError(f"seeds: must lie in 0 .. {MAX_SEED} (the PRNG folds in 32 bits; "
                         f"got {int(outside[0])})")
    return values


def _positive_or_none(name: str, value: float | None) -> float | None:
    if value is not None and not (isinstance(value, (int, float)) and value > 0):
        raise JaxgaError(f"{name}: must be a positive number (got {value!r})")
    return value


def check_arguments(scenario: Scenario, *, variant: str = "hybrid",
                    seeds: int | Sequence[int] = 1, seed_start: int = 0, params: Settings = None,
                    population: int = 300, generations: int = 200, split: str = "optimal",
                    policy: str | None = None, tournament: int = 2, generation_gap: float = 0.9,
                    nnc_share: float = 0.1, time_limit: float | None = None,
                    patience: int | None = None, descent_attempts: int = DESCENT_ATTEMPTS,
                    chunk: int = DEFAULT_CHUNK):
    """Check :func:`solve`'s arguments (cheaply: nothing is compiled or run) and return
    (seeds (S,), settings shape, settings, parameters per setting, Config).

    Raises:
        JaxgaError: naming the first bad argument and its value.
    """
    _positive_or_none("time_limit", time_limit)
    _positive_or_none("patience", patience)
    for name, value in (("chunk", chunk), ("descent_attempts", descent_attempts)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise JaxgaError(f"{name}: must be a whole number >= 1 (got {value!r})")
    seed_values = _seed_list(seeds, seed_start)
    shape, settings = settings_list(params)
    base = params_from_scenario(scenario)
    run_params = [with_overrides(base, s) for s in settings]
    variant_ga_params(variant)
    # More routes than points never help: the fleet's static bound stops at n.
    max_routes = min(int(max(float(p.fleet) for p in run_params)), scenario.n)
    config = Config(population=population, generations=generations,
                    generation_gap=generation_gap, tournament=tournament, split=split,
                    policy=policy or scenario.policy, max_routes=max_routes, nnc_share=nnc_share)
    return seed_values, shape, settings, run_params, config


def solve(scenario: Scenario | str, *, variant: str = "hybrid", seeds: int | Sequence[int] = 1,
          seed_start: int = 0, params: Settings = None, population: int = 300,
          generations: int = 200, split: str = "optimal", policy: str | None = None,
          tournament: int = 2, generation_gap: float = 0.9, nnc_share: float = 0.1,
          ga_params: GAParams | None = None, flight_map: FlightMap | None = None,
          time_limit: float | None = None, patience: int | None = None,
          descend: bool = True, descent_attempts: int = DESCENT_ATTEMPTS,
          chunk: int = DEFAULT_CHUNK, progress: Callable[[int, int], None] | None = None,
          checkpoint: str | Path | None = None, resume: bool = False) -> "Result":
    """Run the GA for every (parameter setting, seed) in one batched call.

    Args:
        scenario: a :class:`Scenario`, or a scenario path or shipped name.
        variant: ``hybrid``, ``aga`` or ``sga`` (Table 5 of the paper).
        seeds: a number of seeds (``seed_start .. seed_start + seeds - 1``) or a list.
        seed_start: first seed when ``seeds`` is a number.
        params: parameter overrides (names: :data:`jaxga.params.OVERRIDE_NAMES`): a mapping
            of numbers or arrays that broadcast together, or a list of override mappings,
            one per setting (see :func:`settings_list`).
        population: NIND. generations: MAXGEN.
        split: ``optimal`` or ``greedy``.
        policy: timing policy (default: the scenario's).
        tournament, generation_gap, nnc_share: see :class:`~jaxga.params.Config`.
        ga_params: GA rates and NNC weights (default: the paper's for ``variant``; when given,
            it decides the variant's behaviour and ``variant`` only labels the result).
        flight_map: precomputed distances (default: computed or read from the cache).
        time_limit: stop after the chunk during which this many seconds of GA have passed.
        patience: stop a stage once no run's best has improved for this many generations.
        descend: fleet descent: after the GA, run it again on every run whose best plan is
            feasible with K UAVs, with the fleet capped at K - 1 (a fresh population, the
            run's key folded with the stage number), and keep the new plan when it is feasible
            and cheaper; repeat while K - 1 is not below
            :func:`~jaxga.diagnose.fleet_lower_bound`. A capped stage that finds no better
            plan is tried again from another fresh population, up to ``descent_attempts``
            stages in a row. The fixed cost per UAV dominates the
            objective, and the GA rarely crosses the infeasible tours between K and K - 1
            routes by itself (under ``flexible`` on factory20 it finds 2-UAV plans this way).
            Off: the paper's GA alone. Every stage is one batched call of the same program.
        descent_attempts: capped stages in a row that may find no better plan before a
            run stops descending.
        chunk: generations per compiled call; checks, progress and stops happen between
            chunks. It changes no result, except where a time limit or patience stops a
            stage (at the end of a chunk).
        progress: called as ``progress(generations_done, generations)`` after each chunk
            (of each stage).
        checkpoint: a ``.npz`` file rewritten after every chunk with all this call needs to
            go on after an interruption (see :mod:`jaxga.checkpoint`).
        resume: go on from ``checkpoint`` when it exists (it must come from the same
            scenario, parameters, seeds and GA options): nothing finished is computed again
            and the results equal an uninterrupted run's.

    Returns:
        A :class:`Result` whose arrays have shape ``settings_shape + (number of seeds,)``.

    Examples:
        >>> r = solve("factory20-open", seeds=2, population=20, generations=5,
        ...           params={"speed": [0.8, 1.5]})
        >>> r.batch_shape
        (2, 2)
    """
    if isinstance(scenario, str):
        scenario = load_scenario(scenario)
    seed_values, shape, settings, run_params, config = check_arguments(
        scenario, variant=variant, seeds=seeds, seed_start=seed_start, params=params,
        population=population, generations=generations, split=split, policy=policy,
        tournament=tournament, generation_gap=generation_gap, nnc_share=nnc_share,
        time_limit=time_limit, patience=patience, descent_attempts=descent_attempts, chunk=chunk)
    fm = flight_map if flight_map is not None else scenario_flight_map(scenario)
    ga_defaults = variant_ga_params(variant)
    longest = max(route_points_bound(p, fm.distances) for p in run_params)
    if longest < scenario.n and longest * config.max_routes >= scenario.n:
        config = dataclasses.replace(config, max_route_points=longest)
    if jax.default_backend() == "cpu":
        per_device = -(-len(run_params) * len(seed_values) // jax.device_count())
        config = dataclasses.replace(config, decode_tile=tile_size(config, scenario.n, per_device))

    _check_float32_range(settings, run_params, fm.distances)
    per_run = [p for p in run_params for _ in seed_values]
    run_seeds = np.tile(seed_values, len(run_params))
    ga = ga_params if ga_params is not None else ga_defaults
    batch = _Batch.build(fm, config, ga, len(per_run), chunk)
    keys = jax.vmap(run_key)(jnp.asarray(run_seeds.astype(np.uint32)))
    request = {
        "jaxga": __version__,
        "scenario": {"source": _scenario_source(scenario), "fingerprint": scenario.fingerprint()},
        "variant": variant, "seeds": seed_values.tolist(),
        "params": settings[0] if isinstance(params, Mapping) and not shape else
                  None if params is None else settings,
        "population": population, "generations": generations, "split": split,
        "policy": config.policy, "tournament": tournament, "generation_gap": generation_gap,
        "nnc_share": nnc_share, "ga_params": {k: np.asarray(v).tolist()
                                              for k, v in dataclasses.asdict(ga).items()},
        "descend": descend, "descent_attempts": descent_attempts, "patience": patience, "time_limit": time_limit,
    }  # what repeat() needs to run the call again
    identity = fingerprint({**{k: v for k, v in request.items() if k != "time_limit"},
                            "chunk": chunk if patience else None})
    saved = checkpoint_io.load(checkpoint, identity) if checkpoint and resume else None
    stages = [_Stage(**s) for s in saved.stages] if saved else []
    # A run descends while it has attempts left at its current cap (a success renews them);
    # its stages depend on nothing but its own seed and parameters, whatever the batch.
    attempts_left = (saved.attempts_left if saved and stages
                     else np.full(len(per_run), descent_attempts if descend else 0))
    current = saved.current if saved else None
    plans = _score(scenario, fm, config, stages[-1].tour, stages[-1].starts, per_run) if stages else []

    def save(snapshot):
        if checkpoint:
            checkpoint_io.save(checkpoint, checkpoint_io.Checkpoint(
                identity, [dataclasses.asdict(s) for s in stages], attempts_left, snapshot))

    while True:
        remaining = None if time_limit is None else time_limit - sum(s.run_s for s in stages)
        if stages and (not attempts_left.any() or (remaining is not None and remaining <= 0)):
            break
        if stages:
            caps = [cap if left else None
                    for cap, left in zip(_descent_caps(plans, per_run, fm.distances), attempts_left)]
            tried = np.array([cap is not None for cap in caps])
            if not tried.any():
                break
            stage_params = [p if cap is None else with_overrides(p, {"fleet": cap})
                            for p, cap in zip(per_run, caps)]
            stage_keys = jax.vmap(jax.random.fold_in, in_axes=(0, None))(keys, len(stages))
        else:
            stage_params, stage_keys = per_run, keys
        trial = batch.run(stage_keys, stage_params, remaining, patience, progress,
                          resume=current, snapshot=save)
        current = None
        trial_plans = _score(scenario, fm, config, trial.tour, trial.starts, per_run)
        if stages:
            better = np.array([go and new.feasible and new.cost < old.cost
                               and new.uavs < old.uavs
                               for go, new, old in zip(tried, trial_plans, plans)])
            attempts_left = np.where(better, descent_attempts,
                                     np.where(tried, attempts_left - 1, 0))
            plans = [new if go else old for go, new, old in zip(better, trial_plans, plans)]
            trial = stages[-1].adopt(trial, better, tried)
        else:
            plans = trial_plans
        stages.append(trial)
        save(None)

    stage = stages[-1]
    broken = ~np.isfinite(np.concatenate([s.best_history for s in stages], axis=1)).all(axis=1)
    if broken.any():
        raise ParameterError(
            f"parameters {settings[int(np.argmax(broken)) // len(seed_values)] or '(the scenario)'}"
            ": the float32 engine overflowed (costs beyond 3.4e38 yuan); use smaller costs or "
            "penalties, or a higher speed")
    batch_shape = shape + (len(seed_values),)
    arrays = {
        "tour": stage.tour, "starts": stage.starts, "cost": stage.cost,
        "best_history": np.minimum.accumulate(
            np.concatenate([s.best_history for s in stages], axis=1), axis=1),
        "mean_history": np.concatenate([s.mean_history for s in stages], axis=1),
    }
    arrays = {k: v.reshape(batch_shape + v.shape[1:]) for k, v in arrays.items()}
    return Result(scenario=scenario, flight_map=fm, config=config, variant=variant,
                  seeds=seed_values, settings_shape=shape, settings=settings, params=per_run,
                  tours=arrays["tour"], starts=arrays["starts"], fitness=arrays["cost"],
                  best_history=arrays["best_history"], mean_history=arrays["mean_history"],
                  plans=plans, stages=len(stages), request=request, memory_bytes=batch.memory_bytes,
                  compile_s=batch.compile_s, run_s=sum(s.run_s for s in stages))


def _check_float32_range(settings, run_params: list[Params], distances) -> None:
    """Refuse a setting whose infeasibility weight would overflow the float32 engine."""
    for setting, p in zip(settings, run_params):
        weight = violation_weight(np, distances, p)
        if not weight <= WEIGHT_LIMIT:
            raise ParameterError(
                f"parameters {setting or '(the scenario)'}: penalties of infeasible plans would "
                f"reach {weight:.3g} yuan per violation, beyond the float32 engine's range "
                f"(at most {WEIGHT_LIMIT:g}); use smaller costs or penalties, or a higher speed")


def _scenario_source(scenario: Scenario) -> str:
    """How to load ``scenario`` again: its shipped name, or its file's absolute path."""
    if scenario.source in shipped_scenarios():
        return scenario.source
    return str(Path(scenario.source).resolve())


def repeat(request: Mapping[str, Any], **options) -> "Result":
    """Run again the :func:`solve` call that ``request`` (a result's ``request``, as in its
    JSON documents) records; with the same library version, the results are identical
    (unless a time limit stopped the original run). ``options`` are passed on (progress,
    checkpoint, flight_map...).

    Raises:
        JaxgaError: the record is incomplete, or the scenario changed since the run.
    """
    try:
        source, recorded = request["scenario"]["source"], request["scenario"]["fingerprint"]
        arguments = {k: request[k] for k in (
            "variant", "seeds", "params", "population", "generations", "split", "policy",
            "tournament", "generation_gap", "nnc_share", "descend", "patience", "time_limit")}
        # Records from before descent attempts existed made one attempt.
        arguments["descent_attempts"] = request.get("descent_attempts", 1)
        ga_params = GAParams(**{k: np.asarray(v) for k, v in request["ga_params"].items()})
    except (KeyError, TypeError) as exc:
        raise JaxgaError(f"request: not a record of a solve() call (missing {exc})") from None
    scenario = load_scenario(source)
    if scenario.fingerprint() != recorded:
        raise JaxgaError(f"request: the scenario {source} changed since the run (fingerprint "
                         f"{scenario.fingerprint()}, recorded {recorded})")
    return solve(scenario, ga_params=ga_params, **arguments, **options)


def _score(scenario, fm: FlightMap, config: Config, tours, starts, per_run) -> list[Plan]:
    """Each run's best tour scored by the float64 oracle under the run's own parameters."""
    return [evaluate_indices(fm.distances, p, routes_of(t, s), policy=config.policy,
                             ids=scenario.node_ids)
            for t, s, p in zip(tours, starts, per_run)]


def _descent_caps(plans: list[Plan], per_run: list[Params], distances) -> list[float | None]:
    """The fleet cap of each run's next descent stage: one UAV fewer than its best feasible
    plan uses, unless that is below the fleet lower bound (None: the run does not descend)."""
    caps = []
    for plan, p in zip(plans, per_run):
        target = plan.uavs - 1
        caps.append(float(target) if plan.feasible and target >= fleet_lower_bound(p, distances) else None)
    return caps


@dataclasses.dataclass(frozen=True)
class _Stage:
    """One GA run of every run of a batch (NumPy arrays, leading axis: runs)."""

    tour: np.ndarray          # (R, n)
    starts: np.ndarray        # (R, n)
    cost: np.ndarray          # (R,) penalised cost the GA saw
    best_history: np.ndarray  # (R, G + 1)
    mean_history: np.ndarray  # (R, G + 1)
    generations_done: int
    run_s: float

    def adopt(self, trial: "_Stage", better: np.ndarray, tried: np.ndarray) -> "_Stage":
        """The stage after ``trial``: this stage's best plans, replaced by the trial's where
        ``better``; the trial's history for the runs that ``tried`` it, this stage's final
        values held for the others (they took no part)."""
        def pick(mask, a, b):
            return np.where(mask.reshape(-1, *[1] * (a.ndim - 1)), a, b)

        held = self.best_history[:, -1:]
        # A rejected attempt shows its search, but never below the best kept (float32 may
        # rank its plan a hair lower than the float64 oracle did).
        attempt = pick(better, trial.best_history, np.maximum(trial.best_history, held))
        return dataclasses.replace(
            trial, tour=pick(better, trial.tour, self.tour),
            starts=pick(better, trial.starts, self.starts), cost=pick(better, trial.cost, self.cost),
            best_history=pick(tried, attempt, held),
            mean_history=pick(tried, trial.mean_history, self.mean_history[:, -1:]))


@dataclasses.dataclass
class _Batch:
    """The compiled programs and device layout of a batch of ``runs`` runs."""

    distances: jax.Array
    ga: GAParams
    config: Config
    runs: int
    padded: int
    across: Any
    replicated: Any
    chunk: int
    compile_s: float = 0.0
    memory_bytes: int = 0

    @classmethod
    def build(cls, fm: FlightMap, config: Config, ga: GAParams, runs: int, chunk: int) -> "_Batch":
        padded, across, replicated = _layout(runs)
        distances = jnp.asarray(fm.distances, jnp.float32)
        ga = jax.tree.map(jnp.asarray, ga)
        if across is not None:
            distances, ga = put((distances, ga), replicated)
        return cls(distances, ga, config, runs, padded, across, replicated,
                   min(chunk, max(config.generations, 1)))

    def _program(self, function, static: dict, args):
        """The compiled program, refused when the machine lacks the memory it needs."""
        clock = time.perf_counter()
        program, needed = _program(function, static, args)
        self.compile_s += time.perf_counter() - clock
        if needed > self.memory_bytes and jax.default_backend() == "cpu":
            # Host devices share the machine's memory; checked once per program, before it
            # first runs (later, the batch's own buffers count as used).
            check_fits(needed, self.runs, self.config.population)
        self.memory_bytes = max(self.memory_bytes, needed)
        return program

    def run(self, keys, per_run: list[Params], time_limit: float | None,
            patience: int | None, progress, *, resume: dict | None = None,
            snapshot: Callable[[dict], None] | None = None) -> _Stage:
        """The GA of every run (keys (R,), one Params each), in chunks of generations.

        ``resume``: a snapshot to go on from; ``snapshot`` is called with one after every
        chunk (see :class:`jaxga.checkpoint.Checkpoint`'s ``current``).
        """
        runs, generations = self.runs, self.config.generations
        # Pad the batch to a multiple of the device count with copies of the last run.
        extra = self.padded - runs
        batched = jax.tree.map(lambda *xs: jnp.asarray(np.stack(xs), jnp.float32),
                               *per_run, *[per_run[-1]] * extra)
        keys = jnp.concatenate([keys, jnp.repeat(keys[-1:], extra, axis=0)])
        if self.across is not None:
            keys, batched = put((keys, batched), self.across)
        if resume is None:
            args = (keys, self.distances, batched, self.ga)
            start = self._program(_start_batch, {"config": self.config}, args)
            clock = time.perf_counter()
            state, (best0, mean0, tour, starts, cost) = jax.block_until_ready(start(*args))
            run_s = agreed_seconds(time.perf_counter() - clock)
            best = fetch(best0)[:runs, None]
            mean = fetch(mean0)[:runs, None]
            tour, starts, cost = (fetch(x)[:runs] for x in (tour, starts, cost))
            done, stopped = 0, False
        else:
            def padded(rows):  # the checkpoint holds the real runs; pad as at the start
                rows = np.asarray(rows)
                return jnp.asarray(np.concatenate([rows, np.repeat(rows[-1:], extra, axis=0)]))

            state = GAState(population=padded(resume["population"]),
                            cost=padded(resume["population_cost"]),
                            key=jax.random.wrap_key_data(padded(resume["key_data"])))
            if self.across is not None:
                state = put(state, self.across)
            best, mean = resume["best"], resume["mean"]
            tour, starts, cost = resume["tour"], resume["starts"], resume["cost"]
            done, run_s, stopped = resume["done"], resume["run_s"], resume["stopped"]
        while done < generations and not stopped:
            counter = jnp.asarray(done, jnp.int32)
            if self.replicated is not None:
                counter = put(counter, self.replicated)
            args = (state, counter, self.distances, batched, self.ga)
            program = self._program(_advance_batch, {"config": self.config, "length": self.chunk},
                                    args)
            clock = time.perf_counter()
            state, out = jax.block_until_ready(program(*args))
            run_s += agreed_seconds(time.perf_counter() - clock)
            steps = min(self.chunk, generations - done)
            done += steps
            best = np.concatenate([best, fetch(out.best)[:runs, :steps]], axis=1)
            mean = np.concatenate([mean, fetch(out.mean)[:runs, :steps]], axis=1)
            tour, starts, cost = (fetch(x)[:runs] for x in (out.tour, out.starts, out.cost))
            stopped = ((time_limit is not None and run_s >= time_limit)
                       or (patience is not None and _stalled(best, patience)))
            if snapshot is not None:
                snapshot({"population": fetch(state.population)[:runs],
                          "population_cost": fetch(state.cost)[:runs],
                          "key_data": fetch(jax.random.key_data(state.key))[:runs],
                          "best": best, "mean": mean, "tour": tour, "starts": starts,
                          "cost": cost, "done": done, "run_s": run_s, "stopped": stopped})
            if progress is not None:
                progress(done, generations)
        return _Stage(tour=tour, starts=starts, cost=cost, best_history=best, mean_history=mean,
                      generations_done=done, run_s=run_s)


def _stalled(best_history: np.ndarray, patience: int) -> bool:
    """Whether no run's best improved during the last ``patience`` generations."""
    if best_history.shape[1] <= patience:
        return False
    return bool((best_history[:, -1] >= best_history[:, -1 - patience]).all())


@dataclasses.dataclass(frozen=True, eq=False)
class Result:
    """The runs of one :func:`solve` call. Arrays have the batch shape
    ``settings_shape + (seeds,)`` in front.

    Attributes:
        scenario, flight_map, config: what was solved, and how.
        variant: the GA variant.
        seeds: (S,) the seeds.
        settings_shape: shape of the parameter settings (``()`` for none).
        settings: the override mapping of each setting, flat in C order.
        params: per-run parameters, flat in C order of the batch.
        tours: (..., n) best tour of each run (points 0..n-1).
        starts: (..., n) bool route starts of that tour.
        fitness: (...) penalised cost the GA saw (float32).
        best_history, mean_history: (..., stages * (G + 1)) best penalised cost so far and
            mean penalised cost per generation, the GA stages one after another (each starts
            at its generation 0; a run that sat a descent stage out holds its values).
        plans: the best plan of each run as scored by the float64 oracle, flat in C order.
        stages: GA stages run: 1, plus the fleet-descent stages (see :func:`solve`).
        request: the arguments of the call, as JSON-able data, with the library version and
            the scenario's source and fingerprint: :func:`repeat` runs it again.
        memory_bytes: memory the batch's largest compiled program needs on all devices, as
            XLA reports it (a batch that would not fit is refused before it runs).
        compile_s: seconds of tracing and compilation (0 when the program was cached).
        run_s: wall seconds of the compiled GA call.
    """

    scenario: Scenario
    flight_map: FlightMap
    config: Config
    variant: str
    seeds: np.ndarray
    settings_shape: tuple[int, ...]
    settings: list[dict[str, float]]
    params: list[Params]
    tours: np.ndarray
    starts: np.ndarray
    fitness: np.ndarray
    best_history: np.ndarray
    mean_history: np.ndarray
    plans: list[Plan]
    stages: int
    request: dict[str, Any]
    memory_bytes: int
    compile_s: float
    run_s: float

    @property
    def generations_done(self) -> int:
        """Generations run, over all stages, each stage's initial population counting as one
        (fewer than configured when a time limit or patience stopped a stage)."""
        return self.best_history.shape[-1] - 1

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """``settings_shape + (number of seeds,)``."""
        return self.fitness.shape

    def _grid(self, values) -> np.ndarray:
        return np.asarray(values).reshape(self.batch_shape)

    @property
    def cost(self) -> np.ndarray:
        """Objective C of each run's best plan (float64 oracle), yuan."""
        return self._grid([p.cost for p in self.plans])

    @property
    def uavs(self) -> np.ndarray:
        """UAVs used by each run's best plan."""
        return self._grid([p.uavs for p in self.plans])

    @property
    def distance(self) -> np.ndarray:
        """Metres flown by each run's best plan."""
        return self._grid([p.distance for p in self.plans])

    @property
    def violations(self) -> np.ndarray:
        """Number of violated constraints of each run's best plan."""
        return self._grid([len(p.violations) for p in self.plans])

    @property
    def feasible(self) -> np.ndarray:
        """Whether each run's best plan may be flown."""
        return self._grid([p.feasible for p in self.plans])

    @property
    def converged_at(self) -> np.ndarray:
        """First generation whose best equals the run's final best."""
        final = self.best_history[..., -1:]
        return np.argmax(self.best_history == final, axis=-1)

    def _flat(self, index) -> int:
        if isinstance(index, (int, np.integer)):
            if not -len(self.plans) <= index < len(self.plans):
                raise IndexError(f"run {index} of {len(self.plans)}")
            return int(index) % len(self.plans)
        return int(np.ravel_multi_index(index, self.batch_shape))

    def plan(self, index=None) -> Plan:
        """The best plan of run ``index`` (flat or a batch index; default: the best run),
        with its A* waypoints."""
        flat = self.best_run() if index is None else self._flat(index)
        routes = routes_of(self.tours.reshape(-1, self.scenario.n)[flat],
                           self.starts.reshape(-1, self.scenario.n)[flat])
        return evaluate_indices(self.flight_map.distances, self.params[flat], routes,
                                policy=self.config.policy, ids=self.scenario.node_ids,
                                flight_map=self.flight_map)

    def best_run(self) -> int:
        """Flat index of the best run: feasible before infeasible, then fewest violations, then
        lowest cost, then lowest index."""
        keys = [(not p.feasible, len(p.violations), p.cost, i) for i, p in enumerate(self.plans)]
        return min(keys)[-1]

    def runs(self) -> list[dict[str, Any]]:
        """One record per run, flat in C order: seed, the setting's parameters, cost, uavs,
        distance, violations (a count), converged_at."""
        converged = self.converged_at.reshape(-1)
        records = []
        for flat, plan in enumerate(self.plans):
            setting, seed = divmod(flat, len(self.seeds))
            records.append({
                "seed": int(self.seeds[seed]),
                "params": dict(self.settings[setting]),
                "cost": plan.cost,
                "uavs": plan.uavs,
                "distance": plan.distance,
                "violations": len(plan.violations),
                "feasible": plan.feasible,
                "converged_at": int(converged[flat]),
            })
        return records

    def to_json(self) -> dict[str, Any]:
        """SPEC 9's solve document: ``{"best": plan, "runs": [...], "timing": {...}}``."""
        return {
            "best": self.plan().to_dict(),
            "runs": self.runs(),
            "timing": {"compile_s": self.compile_s, "run_s": self.run_s},
            "memory_bytes": self.memory_bytes,
            "generations_done": self.generations_done,
            "config": {"variant": self.variant, "stages": self.stages,
                       **dataclasses.asdict(self.config)},
            "request": self.request,
            "scenario": {"name": self.scenario.name, "fingerprint": self.scenario.fingerprint()},
        }

    def summary(self) -> str:
        """Best, median and worst cost, UAV counts and convergence over the runs, as text."""
        cost = self.cost.reshape(-1)
        feasible = self.feasible.reshape(-1)
        uavs = self.uavs.reshape(-1)
        counts = ", ".join(f"{k} UAVs: {int((uavs == k).sum())}" for k in np.unique(uavs))
        return (
            f"{len(cost)} run(s), {int(feasible.sum())} feasible; cost best {cost.min():.2f}, "
            f"median {np.median(cost):.2f}, worst {cost.max():.2f} yuan; {counts}; converged at "
            f"generation {int(np.median(self.converged_at))} (median); compile "
            f"{self.compile_s:.1f} s, run {self.run_s:.2f} s, memory "
            f"{self.memory_bytes / 2**20:.0f} MiB"
        )
