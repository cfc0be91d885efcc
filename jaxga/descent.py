"""The fleet descent: GA stages with one UAV fewer, after the paper's GA (docs/algorithm.md).

After the first stage, every run whose best plan is feasible with K UAVs runs the GA again
from a fresh population (its key folded with the stage number) with the fleet capped at
K - 1, and keeps the new plan when it is feasible, cheaper and uses fewer UAVs; a capped
stage that finds no better plan is tried again, up to ``attempts`` stages in a row, and no
run descends below :func:`~jaxga.diagnose.fleet_lower_bound`. Every stage is one call of the
same compiled program (the cap is a traced parameter), and a run's stages depend on its own
seed and parameters only. :func:`run_stages` drives the stages and their checkpoints.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import jax
import numpy as np

from . import checkpoint as checkpoint_io
from .batch import Batch, Stage
from .diagnose import fleet_lower_bound
from .overrides import with_overrides
from .params import Params
from .plan import Plan
from .stop import Criterion, Status
from .penalty import violation_weight


def descent_caps(plans: list[Plan], per_run: list[Params], distances) -> list[float | None]:
    """The fleet cap of each run's next descent stage: one UAV fewer than its best feasible
    plan uses, unless that is below the fleet lower bound (None: the run does not descend)."""
    caps = []
    for plan, p in zip(plans, per_run):
        target = plan.uavs - 1
        caps.append(float(target) if plan.feasible and target >= fleet_lower_bound(p, distances)
                    else None)
    return caps


def adopt(kept: Stage, trial: Stage, better: np.ndarray, tried: np.ndarray) -> Stage:
    """The stage after ``trial``: ``kept``'s best plans, replaced by the trial's where
    ``better``; the trial's history for the runs that ``tried`` it, ``kept``'s final values
    held for the others (they took no part)."""
    def pick(mask, a, b):
        return np.where(mask.reshape(-1, *[1] * (a.ndim - 1)), a, b)

    held = kept.best_history[:, -1:]
    # A rejected attempt shows its search, but never below the best kept (float32 may rank
    # its plan a hair lower than the float64 oracle did).
    attempt = pick(better, trial.best_history, np.maximum(trial.best_history, held))
    return dataclasses.replace(
        trial, tour=pick(better, trial.tour, kept.tour),
        starts=pick(better, trial.starts, kept.starts), cost=pick(better, trial.cost, kept.cost),
        best_history=pick(tried, attempt, held),
        mean_history=pick(tried, trial.mean_history, kept.mean_history[:, -1:]))


def _best_of(report: Callable[[int, int, float], None] | None, tried: np.ndarray,
             kept: np.ndarray | None) -> Callable[[int, int, np.ndarray], None] | None:
    """A stage's chunk callback for :meth:`Batch.run`: ``report`` fed the best penalised cost
    of the call so far, over the runs that take part in the stage and the plans kept from
    earlier stages (the other runs' stage results are dropped)."""
    if report is None:
        return None

    def chunk(done: int, total: int, best: np.ndarray) -> None:
        least = best[tried].min()
        report(done, total, float(least if kept is None else min(least, kept.min())))

    return chunk


def run_stages(batch: Batch, keys: jax.Array, per_run: list[Params], *, attempts: int,
               stop: Criterion | None, score: Callable[[Stage], list[Plan]],
               progress: Callable[[int], Callable[[int, int, float], None] | None],
               checkpoint: str | Path | None, identity: str, resume: bool
               ) -> tuple[list[Stage], list[Plan]]:
    """The GA stages of every run: the first, then descent stages while any run may descend.

    Args:
        keys: (R,) the runs' PRNG keys; per_run: their parameters.
        attempts: descent attempts per fleet size (0: the first stage only).
        stop: checked after every chunk; a criterion that ends the call starts no new stage.
        score: a stage's best plans, scored by the oracle.
        progress: given a stage number (1 = first), a callback of (generations done,
            generations, best penalised cost of the call so far).
        checkpoint, identity, resume: where and under which request fingerprint to save the
            stages after every chunk, and whether to go on from a saved checkpoint.

    Returns:
        (the stages, one per GA stage run, each holding the best plans so far; those plans).
    """
    saved = checkpoint_io.load(checkpoint, identity) if checkpoint and resume else None
    stages = [Stage(**s) for s in saved.stages] if saved else []
    # A run descends while it has attempts left at its current cap (a success renews them).
    attempts_left = (saved.attempts_left if saved and stages else np.full(len(per_run), attempts))
    current = saved.current if saved else None
    plans = score(stages[-1]) if stages else []
    distances = batch.flight_map.distances

    def save(snapshot):
        if checkpoint:
            checkpoint_io.save(checkpoint, checkpoint_io.Checkpoint(
                identity, [dataclasses.asdict(s) for s in stages], attempts_left, snapshot))

    def call_ended() -> bool:
        stage = stages[-1]
        weight = np.array([violation_weight(np, distances, p) for p in per_run])
        status = Status(sum(s.run_s for s in stages), stage.generations_done,
                        stage.best_history, weight, batch.batch_shape)
        return stop is not None and stop.ends_call(status)

    while not stages or (attempts_left.any() and not call_ended()):
        if stages:
            caps = [cap if left else None
                    for cap, left in zip(descent_caps(plans, per_run, distances), attempts_left)]
            tried = np.array([cap is not None for cap in caps])
            if not tried.any():
                break
            stage_params = [p if cap is None else with_overrides(p, {"fleet": cap})
                            for p, cap in zip(per_run, caps)]
            stage_keys = jax.vmap(jax.random.fold_in, in_axes=(0, None))(keys, len(stages))
        else:
            stage_params, stage_keys, tried = per_run, keys, np.ones(len(per_run), bool)
        trial = batch.run(stage_keys, stage_params, stop, sum(s.run_s for s in stages),
                          _best_of(progress(len(stages) + 1), tried,
                                   stages[-1].best_history[:, -1] if stages else None),
                          warm=not stages, resume=current, snapshot=save)
        current = None
        trial_plans = score(trial)
        if stages:
            better = np.array([go and new.feasible and new.cost < old.cost and new.uavs < old.uavs
                               for go, new, old in zip(tried, trial_plans, plans)])
            attempts_left = np.where(better, attempts, np.where(tried, attempts_left - 1, 0))
            plans = [new if go else old for go, new, old in zip(better, trial_plans, plans)]
            trial = adopt(stages[-1], trial, better, tried)
        else:
            plans = trial_plans
        stages.append(trial)
        save(None)
    return stages, plans
