"""Stopping criteria of a :func:`jaxga.solve` call, composable with ``|``.

A criterion is checked on the host between chunks of generations (``solve(chunk=...)``); it
holds for a batch when it holds for every run. ``MaxRuntime`` and
``TargetCost``/``FirstFeasible`` end the whole call; ``NoImprovement`` ends the GA stage it
fires in (a fleet-descent stage may follow; see docs/algorithm.md). ``TargetCost`` and
``NoImprovement`` also stop each run on its own, inside the compiled program, at the
generation its best first costs at most its target (:meth:`Criterion.run_targets`) or has
gone that many generations without improving (:meth:`Criterion.run_patience`), so a run's
result stays the same alone, in any batch and in any chunks; on CPU, where a device advances
its memetic runs one at a time, a stopped run costs nothing more and the runs still going
get the machine (the paper's GA, and vmapped runs, still compute a stopped run and discard
it).

Examples:
    >>> from jaxga import stop
    >>> rule = stop.MaxRuntime(60) | stop.TargetCost(302.2325)
    >>> rule
    MaxRuntime(60) | TargetCost(302.2325)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .errors import JaxgaError


class Status(NamedTuple):
    """Where a call stands after a chunk (host values)."""

    run_s: float        # wall seconds of the compiled GA calls so far, all stages
    generation: int     # generations done in the current stage
    best: np.ndarray    # (R, g + 1) best penalised cost so far of each run, this stage, yuan
    weight: np.ndarray  # (R,) each run's penalty per violation: a best below it is feasible
    batch_shape: tuple[int, ...] = ()  # the runs as (settings..., seeds); () means (R,)


class Criterion:
    """A stopping criterion: ``ends_stage(status)`` and ``ends_call(status)``."""

    def ends_stage(self, status: Status) -> bool:
        """Whether the current GA stage stops after this chunk."""
        return self.ends_call(status)

    def ends_call(self, status: Status) -> bool:
        """Whether the whole call stops after this chunk (no later stage starts)."""
        return False

    def run_targets(self, shape: tuple[int, ...]) -> np.ndarray | None:
        """(R,) each run's penalised cost, yuan, at which that run stops searching, for the
        runs of a batch of ``shape`` (settings..., seeds); None: none stops on its own."""
        return None

    def run_patience(self) -> int | None:
        """Generations without a better best after which each run stops searching on its
        own; None: none stops for that."""
        return None

    def __or__(self, other: Criterion) -> Criterion:
        return AnyOf(self, other)


class AnyOf(Criterion):
    """Stops when any of its criteria does."""

    def __init__(self, *criteria: Criterion):
        for c in criteria:
            if not isinstance(c, Criterion):
                raise JaxgaError(f"stop: expected a criterion (got {c!r})")
        self.criteria = tuple(x for c in criteria
                              for x in (c.criteria if isinstance(c, AnyOf) else (c,)))

    def ends_stage(self, status: Status) -> bool:
        # Every run may have stopped by another of its criteria (a target, the patience).
        return any(c.ends_stage(status) for c in self.criteria) or bool(
            _stopped_runs(self, status).all())

    def ends_call(self, status: Status) -> bool:
        # Every run may hold a target of another criterion, so that no one criterion holds.
        return any(c.ends_call(status) for c in self.criteria) or _at_targets(self, status)

    def run_targets(self, shape: tuple[int, ...]) -> np.ndarray | None:
        # Of a run's targets, the least demanding (the largest) is the first it meets.
        targets = [t for c in self.criteria if (t := c.run_targets(shape)) is not None]
        return np.maximum.reduce(targets) if targets else None

    def run_patience(self) -> int | None:
        patience = [p for c in self.criteria if (p := c.run_patience()) is not None]
        return min(patience) if patience else None

    def __repr__(self) -> str:
        return " | ".join(map(repr, self.criteria))


def _held(criterion: Criterion, status: Status) -> np.ndarray | None:
    """(R,) whether each run's best is at most its target of ``criterion`` (None: none)."""
    targets = criterion.run_targets(status.batch_shape or status.best.shape[:1])
    return None if targets is None else status.best[:, -1] <= targets


def _at_targets(criterion: Criterion, status: Status) -> bool:
    """Whether every run's best is at most its target of ``criterion`` (False: it has none)."""
    held = _held(criterion, status)
    return held is not None and bool(held.all())


def _stalled(best: np.ndarray, patience: int) -> np.ndarray:
    """(R,) whether each run's least cost so far, of its history ``best`` (R, g + 1), has
    not fallen during the last ``patience`` generations (as the engines count it)."""
    if best.shape[1] <= patience:
        return np.zeros(best.shape[0], bool)
    record = np.minimum.accumulate(best, axis=1)
    return record[:, -1] >= record[:, -1 - patience]


def _stopped_runs(criterion: Criterion, status: Status) -> np.ndarray:
    """(R,) whether each run has stopped searching on its own: at its target or out of
    patience, by ``criterion``'s (all False where it gives neither)."""
    held = _held(criterion, status)
    stopped = np.zeros(status.best.shape[0], bool) if held is None else held
    if (patience := criterion.run_patience()) is not None:
        stopped = stopped | _stalled(status.best, patience)
    return stopped


def _positive(name: str, value, whole: bool = False):
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    ok = ok and value > 0 and (not whole or float(value).is_integer())
    if not ok:
        raise JaxgaError(f"{name}: must be a positive {'whole ' if whole else ''}number "
                         f"(got {value!r})")
    return value


class MaxRuntime(Criterion):
    """Stops the call after the chunk during which ``seconds`` of GA run time have passed."""

    def __init__(self, seconds: float):
        self.seconds = _positive("MaxRuntime.seconds", seconds)

    def ends_call(self, status: Status) -> bool:
        return status.run_s >= self.seconds

    def __repr__(self) -> str:
        return f"MaxRuntime({self.seconds!r})"


class NoImprovement(Criterion):
    """Stops each run once its best has not improved for ``generations`` generations, and a
    stage once every run has stopped (no run's best improved during the last
    ``generations``): a run's stop does not depend on the other runs of its batch."""

    def __init__(self, generations: int):
        self.generations = int(_positive("NoImprovement.generations", generations, whole=True))

    def run_patience(self) -> int | None:
        return self.generations

    def ends_stage(self, status: Status) -> bool:
        return bool(_stalled(status.best, self.generations).all())

    def __repr__(self) -> str:
        return f"NoImprovement({self.generations})"


class TargetCost(Criterion):
    """Stops the call once every run's best costs at most ``cost`` yuan (within ``rtol``,
    the float32 engine's rounding): e.g. a known optimum. ``cost`` is a number, or an array
    that broadcasts to the batch shape ``settings_shape + (seeds,)`` (one target per
    setting: shape ``settings_shape + (1,)``). Each run stops searching at the generation
    its best first meets its target, the others going on (:meth:`run_targets`)."""

    def __init__(self, cost, rtol: float = 1e-5):
        try:
            self.cost = np.asarray(cost, dtype=float)
        except (TypeError, ValueError):
            self.cost = np.asarray(np.nan)
        self.rtol = float(rtol)
        with np.errstate(over="ignore", invalid="ignore"):
            threshold = self.cost + self.rtol * np.abs(self.cost)
        if not (np.isfinite(self.cost).all() and np.isfinite(threshold).all()):
            raise JaxgaError(f"TargetCost.cost: must be finite numbers (got {cost!r})")

    def ends_call(self, status: Status) -> bool:
        return _at_targets(self, status)

    def run_targets(self, shape: tuple[int, ...]) -> np.ndarray:
        try:
            target = np.broadcast_to(self.cost, shape).reshape(-1)
        except ValueError:
            raise JaxgaError(f"TargetCost.cost: shape {self.cost.shape} does not broadcast to "
                             f"the batch shape {shape}") from None
        return target + self.rtol * np.abs(target)

    def __repr__(self) -> str:
        value = self.cost.item() if self.cost.ndim == 0 else self.cost.tolist()
        return f"TargetCost({value!r})"


class FirstFeasible(Criterion):
    """Stops the call once every run holds a feasible plan."""

    def ends_call(self, status: Status) -> bool:
        return bool((status.best[:, -1] < status.weight).all())

    def __repr__(self) -> str:
        return "FirstFeasible()"


def from_options(time_limit: float | None, patience: int | None,
                 stop: Criterion | None) -> Criterion | None:
    """The criterion of :func:`jaxga.solve`'s ``time_limit``, ``patience`` and ``stop``."""
    rules = [c for c in (time_limit and MaxRuntime(time_limit),
                         patience and NoImprovement(patience), stop) if c]
    return AnyOf(*rules) if rules else None
