"""Result: the runs of one :func:`jaxga.solve` call, as arrays with the batch axes in front,
their best plans scored by the float64 oracle, summaries and the JSON document (docs/cli.md).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .distances import FlightMap
from .evaluate import evaluate_routes
from .ga.decode import routes_of
from .params import Config, Params
from .plan import Plan
from .scenario import Scenario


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

    def __repr__(self) -> str:
        best = self.plans[self.best_run()]
        state = "feasible" if best.feasible else "infeasible"
        return (f"Result({self.scenario.name!r}, variant={self.variant!r}, "
                f"batch_shape={self.batch_shape}, best={best.cost:.4f} yuan with {best.uavs} "
                f"UAVs ({state}), {int(self.feasible.sum())}/{self.feasible.size} runs feasible)")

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
        return evaluate_routes(self.scenario, self.flight_map.distances, self.params[flat],
                               routes, policy=self.config.policy, flight_map=self.flight_map)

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
        """The solve document of docs/cli.md: ``{"best": plan, "runs": [...], "timing": {...}}``."""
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
