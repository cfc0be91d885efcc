"""solve(): seeds x parameter settings -> one jit-compiled, vmapped GA call -> Result (SPEC 6, 7).

Every run has its own PRNG key, derived from its seed alone (``fold_in(key(0), seed)``), and
its own numeric parameters, so a run's result never depends on the batch it sits in. The
batch is compiled once per static :class:`~jaxga.params.Config` and set of array shapes; new
parameter values of the same shapes reuse the compiled program.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from .astar import FlightMap, flight_map as scenario_flight_map
from .errors import JaxgaError, ParameterError
from .evaluate import evaluate_indices
from .ga.decode import routes_of
from .ga.engine import RunOutput, run
from .ga.instance import make_instance
from .params import Config, GAParams, Params, default_ga_params, params_from_scenario, with_overrides
from .plan import Plan
from .scenario import Scenario, load_scenario

BASE_SEED = 0
_compiled_programs: dict[Any, Any] = {}
_lowerings = 0


def lowering_count() -> int:
    """How many batched GA programs this process has traced and compiled."""
    return _lowerings


def run_key(seed: int) -> jax.Array:
    """The PRNG key of the run with this seed."""
    return jax.random.fold_in(jax.random.key(BASE_SEED), seed)


def _batched(keys, distances, params, ga, config: Config) -> RunOutput:
    global _lowerings
    _lowerings += 1  # runs while tracing only
    return jax.vmap(lambda k, p: run(k, make_instance(distances, p), ga, config))(keys, params)


def _program(config: Config, args):
    """The compiled batched GA for ``config`` and these argument shapes, compiled on first use."""
    signature = (config, jax.tree.structure(args),
                 tuple((x.shape, str(x.dtype)) for x in jax.tree.leaves(args)))
    if signature not in _compiled_programs:
        jitted = jax.jit(_batched, static_argnames="config")
        _compiled_programs[signature] = jitted.lower(*args, config=config).compile()
    return _compiled_programs[signature]


def settings_grid(base: Params, overrides: Mapping[str, Any] | None):
    """Broadcast named overrides (scalars or arrays) into one :class:`Params` per setting.

    Returns:
        (shape of the settings, the settings' values by name as arrays of that shape,
        a list of Params in C order).
    """
    overrides = dict(overrides or {})
    arrays = {}
    for name, value in overrides.items():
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
    runs = [with_overrides(base, {k: float(a[idx]) for k, a in arrays.items()})
            for idx in np.ndindex(shape)]
    return shape, arrays, runs


def _seed_list(seeds: int | Sequence[int], seed_start: int) -> np.ndarray:
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        if seeds < 1:
            raise JaxgaError(f"seeds: must be at least 1 (got {seeds!r})")
        return np.arange(seed_start, seed_start + int(seeds))
    values = np.asarray(list(seeds))
    if values.ndim != 1 or len(values) == 0 or not np.issubdtype(values.dtype, np.integer):
        raise JaxgaError(f"seeds: expected a count or a list of whole numbers (got {seeds!r})")
    return values.astype(int)


def solve(scenario: Scenario | str, *, variant: str = "hybrid", seeds: int | Sequence[int] = 1,
          seed_start: int = 0, params: Mapping[str, Any] | None = None, population: int = 300,
          generations: int = 200, split: str = "optimal", policy: str | None = None,
          tournament: int = 2, generation_gap: float = 0.9, nnc_share: float = 0.1,
          ga_params: GAParams | None = None, flight_map: FlightMap | None = None) -> "Result":
    """Run the GA for every (parameter setting, seed) in one batched call.

    Args:
        scenario: a :class:`Scenario`, or a scenario path or shipped name.
        variant: ``hybrid``, ``aga`` or ``sga`` (Table 5 of the paper).
        seeds: a number of seeds (``seed_start .. seed_start + seeds - 1``) or a list.
        seed_start: first seed when ``seeds`` is a number.
        params: parameter overrides by name (see :data:`jaxga.params.OVERRIDE_NAMES`); each a
            number or an array. Arrays broadcast together into the settings' shape.
        population: NIND. generations: MAXGEN.
        split: ``optimal`` or ``greedy``.
        policy: timing policy (default: the scenario's).
        tournament, generation_gap, nnc_share: see :class:`~jaxga.params.Config`.
        ga_params: GA rates and NNC weights (default: the paper's).
        flight_map: precomputed distances (default: computed or read from the cache).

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
    fm = flight_map if flight_map is not None else scenario_flight_map(scenario)
    seed_values = _seed_list(seeds, seed_start)
    shape, settings, run_params = settings_grid(params_from_scenario(scenario), params)
    config = Config(population=population, generations=generations,
                    generation_gap=generation_gap, tournament=tournament, variant=variant,
                    split=split, policy=policy or scenario.policy,
                    max_routes=int(max(float(p.fleet) for p in run_params)), nnc_share=nnc_share)

    per_run = [p for p in run_params for _ in seed_values]
    batched = jax.tree.map(lambda *xs: jnp.asarray(np.stack(xs), jnp.float32), *per_run)
    keys = jax.vmap(run_key)(jnp.asarray(np.tile(seed_values, len(run_params))))
    ga = jax.tree.map(jnp.asarray, ga_params if ga_params is not None else default_ga_params())
    args = (keys, jnp.asarray(fm.distances, jnp.float32), batched, ga)

    started = time.perf_counter()
    program = _program(config, args)
    compiled = time.perf_counter()
    out = jax.block_until_ready(program(*args))
    finished = time.perf_counter()

    batch_shape = shape + (len(seed_values),)
    arrays = {k: np.asarray(v).reshape(batch_shape + np.shape(v)[1:]) for k, v in out._asdict().items()}
    return Result.build(scenario, fm, config, seed_values, settings, per_run, arrays,
                        compile_s=compiled - started, run_s=finished - compiled)


@dataclasses.dataclass(frozen=True, eq=False)
class Result:
    """The runs of one :func:`solve` call. Arrays have the batch shape
    ``settings_shape + (seeds,)`` in front.

    Attributes:
        scenario, flight_map, config: what was solved, and how.
        seeds: (S,) the seeds.
        settings: parameter values by name, each of ``settings_shape``.
        params: per-run parameters, flat in C order of the batch.
        tours: (..., n) best tour of each run (points 0..n-1).
        starts: (..., n) bool route starts of that tour.
        fitness: (...) penalised cost the GA saw (float32).
        best_history, mean_history: (..., G + 1) best and mean penalised cost per generation.
        plans: the best plan of each run as scored by the float64 oracle, flat in C order.
        compile_s: seconds of tracing and compilation (0 when the program was cached).
        run_s: wall seconds of the compiled GA call.
    """

    scenario: Scenario
    flight_map: FlightMap
    config: Config
    seeds: np.ndarray
    settings: dict[str, np.ndarray]
    params: list[Params]
    tours: np.ndarray
    starts: np.ndarray
    fitness: np.ndarray
    best_history: np.ndarray
    mean_history: np.ndarray
    plans: list[Plan]
    compile_s: float
    run_s: float

    @classmethod
    def build(cls, scenario, fm, config, seeds, settings, params, arrays, *, compile_s, run_s):
        """Score each run's best tour with the oracle and assemble the result."""
        tours = arrays["tour"].reshape(-1, scenario.n)
        starts = arrays["starts"].reshape(-1, scenario.n)
        plans = [evaluate_indices(fm.distances, p, routes_of(t, s), policy=config.policy,
                                  ids=scenario.node_ids)
                 for t, s, p in zip(tours, starts, params)]
        return cls(scenario=scenario, flight_map=fm, config=config, seeds=seeds,
                   settings=settings, params=params, tours=arrays["tour"], starts=arrays["starts"],
                   fitness=arrays["cost"], best_history=arrays["best_history"],
                   mean_history=arrays["mean_history"], plans=plans, compile_s=compile_s,
                   run_s=run_s)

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
            index = np.unravel_index(flat, self.batch_shape)
            records.append({
                "seed": int(self.seeds[index[-1]]),
                "params": {k: float(v[index[:-1]]) for k, v in self.settings.items()},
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
            "config": dataclasses.asdict(self.config),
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
            f"{self.compile_s:.1f} s, run {self.run_s:.2f} s"
        )
