"""A batch of runs on the devices: compiled programs, device layout, chunks of generations.

:class:`Batch` compiles the engine's start and advance programs once per static
:class:`~jaxga.params.Config` and set of array shapes (cached for the process), lays the
run axis over every device of every process (see :mod:`jaxga._processes`), and runs one GA
stage of every run in chunks of generations (:meth:`Batch.run`): checks, stopping criteria,
progress and checkpoints happen between chunks, on the host, and change no result.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from ._processes import agreed_seconds, fetch, put
from .distances import FlightMap
from .ga import engine as ga_engine
from .search import engine as memetic_engine
from .checkpoint import ENGINE_PREFIX
from .diagnose import fleet_lower_bound
from .ga.instance import make_instance
from .memory import check_fits, program_bytes
from . import program_store
from .params import Config, GAParams, Params
from .penalty import violation_weight
from .stop import Criterion, Status

_compiled_programs: dict[Any, Any] = {}
_lowerings = 0
NO_PATIENCE = np.iinfo(np.int32).max  # a run's patience where no criterion gives one: never


def lowering_count() -> int:
    """How many batched GA programs this process has traced and compiled."""
    return _lowerings


def engine(config: Config):
    """The engine module of a configuration: :mod:`jaxga.search.engine` (memetic) or
    :mod:`jaxga.ga.engine` (the paper's GA); both offer ``init``, ``advance``, ``births`` and
    ``best_so_far``."""
    return ga_engine if config.search is None else memetic_engine


def _start_batch(keys, distances, params, ga_params, initial, config: Config):
    runs = engine(config)

    def one(key, p):
        inst = make_instance(distances, p)
        state = runs.init(key, inst, ga_params, config, initial)
        return state, (state.cost.min(), state.cost.mean(),
                       *runs.best_so_far(state, inst, config))

    return jax.vmap(one)(keys, params)


def _advance_batch(state, done, end, patience, distances, params, floors, targets, ga_params,
                   config: Config, length: int, across=None):
    """``length`` generations of every run from ``done`` to at most ``end`` in all (``config``
    is :meth:`~jaxga.params.Config.program`'s; ``patience``: () int32 generations
    without a better best after which a run stops, :data:`NO_PATIENCE` for none; ``floors``:
    each run's fleet lower bound; ``targets``: each run's cost at which it stops, -inf for
    none); with ``config.run_tile``, each device's runs ``run_tile`` at a time (``across``:
    the sharding of the run axis, if the runs are laid over several devices)."""
    runs = engine(config)

    def local(state, params, floors, targets, done, end, patience, distances, ga_params):
        def one(s, p, floor, target):
            inst = make_instance(distances, p)._replace(fleet_floor=floor, target=target,
                                                        patience=patience)
            return runs.advance(s, done, end, inst, ga_params, config, length)

        rows = (state, params, floors, targets)
        if config.run_tile is None:
            return jax.vmap(one)(*rows)
        # One run at a time unbatched, so that a run's own conditions (its target, its
        # patience) stay branches.
        return jax.lax.map(lambda x: one(*x), rows,
                           batch_size=None if config.run_tile == 1 else config.run_tile)

    if config.run_tile is None or across is None:
        return local(state, params, floors, targets, done, end, patience, distances, ga_params)
    # Each device advances its own runs; nothing passes between devices, so there is no
    # collective whose replication the check would guard.
    spec, whole = across.spec, jax.sharding.PartitionSpec()
    return jax.shard_map(local, mesh=across.mesh,
                         in_specs=(spec, spec, spec, spec) + (whole,) * 5,
                         out_specs=spec, check_vma=False)(state, params, floors, targets, done,
                                                          end, patience, distances, ga_params)


def run_thresholds(targets: np.ndarray | None, count: int) -> np.ndarray:
    """(count,) float32 each run's target as the engine compares it: the largest float32 at
    most the host's float64 target (-inf: none), so that a run the engine stops is one the
    host's criterion counts as at its target, and the other way round."""
    if targets is None:
        return np.full(count, -np.inf, np.float32)
    wide = np.asarray(targets, np.float64)
    with np.errstate(over="ignore"):  # beyond float32: inf, then its largest finite value
        narrow = wide.astype(np.float32)
    return np.where(narrow > wide, np.nextafter(narrow, np.float32(-np.inf)), narrow)


def fleet_floors(distances: np.ndarray, per_run: list[Params]) -> np.ndarray:
    """(R,) int32 each run's :func:`~jaxga.diagnose.fleet_lower_bound`, computed once per
    distinct parameter set (the seeds of a setting share theirs)."""
    bounds = {}
    floors = []
    for p in per_run:
        leaves = jax.tree.leaves(p)
        key = tuple((np.asarray(x).dtype.str, np.asarray(x).shape, np.asarray(x).tobytes())
                    for x in leaves)
        if key not in bounds:
            bounds[key] = fleet_lower_bound(p, distances)
        floors.append(bounds[key])
    return np.asarray(floors, np.int32)


def _program(function, static: dict, args, out_shardings=None):
    """``function`` compiled for these static arguments and argument shapes (and, if given,
    the sharding of every output), on first use (where the persistent cache is on, from or
    into :mod:`jaxga.program_store`); with the bytes it needs on all local devices."""
    global _lowerings
    signature = (function.__name__, tuple(sorted(static.items())), jax.tree.structure(args),
                 tuple((x.shape, str(x.dtype)) for x in jax.tree.leaves(args)), out_shardings)
    if signature not in _compiled_programs:
        _lowerings += 1
        jitted = jax.jit(function, static_argnames=tuple(static), out_shardings=out_shardings)
        shardings = tuple(str(getattr(x, "sharding", None)) for x in jax.tree.leaves(args))
        compiled = program_store.compiled(jitted, args, static, (signature, shardings))
        _compiled_programs[signature] = compiled, program_bytes(compiled, jax.local_device_count())
    return _compiled_programs[signature]


def interleaved(padded: int, devices: int) -> np.ndarray:
    """(padded,) the run at each place of the run axis when the places are laid over
    ``devices`` devices in equal blocks: run r on device r mod devices, so that the seeds of
    a setting, and the settings of a sweep, share every device (the runs of one setting
    often cost alike, and a run at its target costs nothing more)."""
    return np.arange(padded).reshape(-1, devices).T.ravel()


def layout(count: int):
    """(padded batch size, sharding of the run axis, replicated sharding) over the devices
    of every process; None shardings on a single device."""
    devices = jax.devices()
    if len(devices) == 1:
        return count, None, None
    mesh = jax.sharding.Mesh(np.array(devices), ("runs",))
    padded = -(-count // len(devices)) * len(devices)
    return (padded, jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("runs")),
            jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec()))


@dataclasses.dataclass(frozen=True)
class Stage:
    """One GA stage of every run of a batch (NumPy arrays, leading axis: runs)."""

    tour: np.ndarray          # (R, n) best tour of each run
    starts: np.ndarray        # (R, n) bool route starts of that tour
    cost: np.ndarray          # (R,) penalised cost the GA saw, yuan
    best_history: np.ndarray  # (R, G + 1) best penalised cost so far per generation
    mean_history: np.ndarray  # (R, G + 1) mean penalised cost per generation
    generations_done: int
    run_s: float


@dataclasses.dataclass
class Batch:
    """The compiled programs and device layout of a batch of ``runs`` runs."""

    flight_map: FlightMap
    distances: jax.Array  # (N, N) float32 metres (N = n + 1, more with several centres)
    ga: GAParams
    initial: jax.Array  # (M, n) int32 warm-start tours of the first stage (M may be 0)
    config: Config
    batch_shape: tuple[int, ...]  # the runs as settings_shape + (seeds,)
    runs: int
    padded: int
    across: Any
    replicated: Any
    chunk: int
    order: np.ndarray  # (padded,) the run at each place of the run axis (interleaved)
    compile_s: float = 0.0
    memory_bytes: int = 0

    @classmethod
    def build(cls, fm: FlightMap, config: Config, ga: GAParams, initial: np.ndarray,
              batch_shape: tuple[int, ...], chunk: int) -> Batch:
        runs = int(np.prod(batch_shape))
        padded, across, replicated = layout(runs)
        distances = jnp.asarray(fm.distances, jnp.float32)
        ga = jax.tree.map(jnp.asarray, ga)
        initial = jnp.asarray(initial, jnp.int32)
        if across is not None:
            distances, ga, initial = put((distances, ga, initial), replicated)
        order = interleaved(padded, 1 if across is None else len(jax.devices()))
        return cls(fm, distances, ga, initial, config, batch_shape, runs, padded, across, replicated,
                   chunk, order)

    def _program(self, function, static: dict, args, out_shardings=None):
        """The compiled program, refused when the machine lacks the memory it needs."""
        clock = time.perf_counter()
        program, needed = _program(function, static, args, out_shardings)
        self.compile_s += time.perf_counter() - clock
        if needed > self.memory_bytes and jax.default_backend() == "cpu":
            # Host devices share the machine's memory; checked once per program, before it
            # first runs (later, the batch's own buffers count as used).
            check_fits(needed, self.runs, self.config.population)
        self.memory_bytes = max(self.memory_bytes, needed)
        return program

    def _placed(self, rows):
        """Rows of the real runs (R, ...) padded to the device multiple with copies of the
        last, at their places on the run axis (:func:`interleaved`)."""
        padded = jnp.concatenate([rows, jnp.repeat(rows[-1:], self.padded - self.runs, axis=0)])
        return padded[jnp.asarray(self.order)]

    def _runs(self, x: jax.Array) -> np.ndarray:
        """The host rows of the real runs, in run order, of an array laid over the run axis."""
        placed = fetch(x)
        return placed[np.argsort(self.order)][: self.runs]

    def _state_arrays(self, state) -> dict[str, np.ndarray]:
        """The host arrays of an engine state's fields for a checkpoint (the real runs only,
        in run order; the PRNG key as its key data)."""
        return {ENGINE_PREFIX + name: self._runs(jax.random.key_data(value) if name == "key"
                                                 else value)
                for name, value in state.items()}

    def _start(self, keys, batched, floors, targets, patience, warm: bool):
        """Generation 0 of every run: (state, best, mean, tour, starts, cost, seconds). An
        engine whose generation 0 is educated by its advance program (``births``) gets it
        there, so that the education compiles once."""
        initial = self.initial if warm else self.initial[:0]
        args = (keys, self.distances, batched, self.ga, initial)
        # Every output laid over the runs: a field alike in every run (a zero counter) could
        # otherwise come out replicated, and the chunks' program takes it laid over the runs.
        start = self._program(_start_batch, {"config": self.config.program()}, args,
                              self.across)
        clock = time.perf_counter()
        state, (best0, mean0, tour, starts, cost) = jax.block_until_ready(start(*args))
        seconds = agreed_seconds(time.perf_counter() - clock)
        done = -engine(self.config).births(self.config)
        while done < 0:
            state, out, elapsed = self._advance(state, done, patience, batched, floors, targets)
            best0, mean0, tour, starts, cost = out.best[:, -1], out.mean[:, -1], *out[2:]
            seconds += elapsed
            done += self.chunk
        rows = [self._runs(x) for x in (best0, mean0, tour, starts, cost)]
        return state, rows[0][:, None], rows[1][:, None], *rows[2:], seconds

    def _advance(self, state, done: int, patience: int, batched, floors, targets):
        """One chunk of generations from ``done``: (state, Chunk, seconds)."""
        scalars = tuple(jnp.asarray(x, jnp.int32)
                        for x in (done, self.config.generations, patience))
        if self.replicated is not None:
            scalars = put(scalars, self.replicated)
        args = (state, *scalars, self.distances, batched, floors, targets, self.ga)
        program = self._program(_advance_batch, {"config": self.config.program(),
                                                 "length": self.chunk, "across": self.across},
                                args)
        clock = time.perf_counter()
        state, out = jax.block_until_ready(program(*args))
        return state, out, agreed_seconds(time.perf_counter() - clock)

    def _resumed(self, saved: dict):
        """The state of a checkpointed stage in progress, laid out as at its start."""
        fields = {name.removeprefix(ENGINE_PREFIX): self._placed(jnp.asarray(value))
                  for name, value in saved.items() if name.startswith(ENGINE_PREFIX)}
        fields["key"] = jax.random.wrap_key_data(fields["key"])
        state_type = ga_engine.GAState if self.config.search is None else memetic_engine.MemeticState
        state = state_type(**fields)
        return state if self.across is None else put(state, self.across)

    def run(self, keys, per_run: list[Params], stop: Criterion | None, run_s_before: float,
            progress: Callable[[int, int, np.ndarray], None] | None, *, warm: bool = False,
            resume: dict | None = None,
            snapshot: Callable[[dict], None] | None = None) -> Stage:
        """One GA stage of every run (keys (R,), one Params each), in chunks of generations.

        Args:
            stop: checked after every chunk (``run_s_before``: GA seconds of earlier stages).
            progress: called as ``progress(generations done, generations, best)`` with
                ``best`` (R,) each run's best penalised cost so far.
            warm: start from the batch's warm-start tours.
            resume: a snapshot to go on from; ``snapshot`` is called with one after every
                chunk (see :class:`jaxga.checkpoint.Checkpoint`'s ``current``).
        """
        runs, generations = self.runs, self.config.generations
        batched = jax.tree.map(lambda *xs: self._placed(jnp.asarray(np.stack(xs), jnp.float32)),
                               *per_run)
        keys = self._placed(keys)
        search = self.config.search
        floors = self._placed(jnp.asarray(
            fleet_floors(self.flight_map.distances, per_run)
            if search is not None and search.eject
            and per_run[0].vehicles is None  # the bound models one type
            else np.zeros(runs, np.int32)))  # 0: never binds
        shape = self.batch_shape or (runs,)
        targets = self._placed(jnp.asarray(
            run_thresholds(None if stop is None else stop.run_targets(shape), runs)))
        patience = min((stop and stop.run_patience()) or NO_PATIENCE, NO_PATIENCE)
        if self.across is not None:
            keys, batched, floors, targets = put((keys, batched, floors, targets), self.across)
        weight = np.array([violation_weight(np, self.flight_map.distances, p) for p in per_run])
        if resume is None:
            state, best, mean, tour, starts, cost, run_s = self._start(
                keys, batched, floors, targets, patience, warm)
            done, stopped = 0, False
        else:
            state = self._resumed(resume)
            best, mean = resume["best"], resume["mean"]
            tour, starts, cost = resume["tour"], resume["starts"], resume["cost"]
            done, run_s, stopped = resume["done"], resume["run_s"], resume["stopped"]
        while done < generations and not stopped:
            state, out, elapsed = self._advance(state, done, patience, batched, floors, targets)
            run_s += elapsed
            steps = min(self.chunk, generations - done)
            done += steps
            best = np.concatenate([best, self._runs(out.best)[:, :steps]], axis=1)
            mean = np.concatenate([mean, self._runs(out.mean)[:, :steps]], axis=1)
            tour, starts, cost = (self._runs(x) for x in (out.tour, out.starts, out.cost))
            stopped = stop is not None and stop.ends_stage(
                Status(run_s_before + run_s, done, best, weight, self.batch_shape))
            if snapshot is not None:
                snapshot({**self._state_arrays(state), "best": best, "mean": mean, "tour": tour, "starts": starts,
                          "cost": cost, "done": done, "run_s": run_s, "stopped": stopped})
            if progress is not None:
                progress(done, generations, best[:, -1])
        return Stage(tour=tour, starts=starts, cost=cost, best_history=best, mean_history=mean,
                     generations_done=done, run_s=run_s)
