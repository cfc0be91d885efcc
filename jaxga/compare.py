"""Comparison of GA variants on one scenario (the paper's Table 5)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .params import VARIANTS
from .progress import Progress
from .result import Result
from .solve import solve
from .stats import summarise


@dataclasses.dataclass(frozen=True, eq=False)
class Comparison:
    """One :class:`~jaxga.result.Result` per variant, same seeds and parameters."""

    results: dict[str, Result]

    def rows(self) -> list[dict[str, Any]]:
        """Per variant: the best run's convergence generation, UAVs, distance, cost and
        violations (Table 5 reports the best of 10 runs), and the spread over seeds."""
        rows = []
        for name, r in self.results.items():
            best = r.best_run()
            plan = r.plans[best]
            summary = summarise(r.cost.reshape(-1), r.uavs.reshape(-1), r.feasible.reshape(-1))
            rows.append({
                "variant": name,
                "converged_at": int(r.converged_at.reshape(-1)[best]),
                "uavs": plan.uavs,
                "distance": plan.distance,
                "cost": plan.cost,
                "violations": len(plan.violations),
                "median_cost": summary["median_cost"],
                "worst_cost": summary["worst_cost"],
                "median_converged_at": float(np.median(r.converged_at)),
                "uav_counts": summary["uavs"],
                "feasible_share": summary["feasible_share"],
                "routes": ["-".join(map(str, route.points)) for route in plan.routes],
                "run_s": r.run_s,
                "compile_s": r.compile_s,
            })
        return rows

    def to_json(self) -> dict[str, Any]:
        """The comparison document: per variant its summary row and its runs."""
        return {
            "variants": {row["variant"]: {"summary": row, "runs": self.results[row["variant"]].runs()}
                         for row in self.rows()},
            "policy": next(iter(self.results.values())).config.policy,
            "timing": {"compile_s": sum(r.compile_s for r in self.results.values()),
                       "run_s": sum(r.run_s for r in self.results.values())},
        }


def variant_checkpoint(checkpoint: str | Path, variant: str) -> Path:
    """The checkpoint file of one variant of a comparison: ``-VARIANT`` added to the name.

    Examples:
        >>> variant_checkpoint("out/checkpoint.npz", "sga").as_posix()
        'out/checkpoint-sga.npz'
    """
    path = Path(checkpoint)
    return path.with_name(f"{path.stem}-{variant}{path.suffix}")


def compare(scenario, *, variants: Sequence[str] = VARIANTS, seeds: int | Sequence[int] = 10,
            checkpoint: str | Path | None = None,
            progress: Callable[[str], Callable[[Progress], None] | None] | None = None,
            **solve_options) -> Comparison:
    """Solve ``scenario`` with each variant on the same seeds (one batched call per variant).

    ``checkpoint``: a ``.npz`` path; each variant checkpoints to its
    :func:`variant_checkpoint` (see :func:`~jaxga.solve.solve`). ``progress``: given a
    variant's name, returns the ``progress`` callback of its :func:`~jaxga.solve.solve` (or
    None).

    Examples:
        >>> c = compare("factory20-open", seeds=4, variants=("hybrid", "sga"), population=20,
        ...             generations=4)
        >>> [row["variant"] for row in c.rows()]
        ['hybrid', 'sga']
    """
    def run(variant):
        own = None if checkpoint is None else variant_checkpoint(checkpoint, variant)
        return solve(scenario, variant=variant, seeds=seeds, checkpoint=own,
                     progress=None if progress is None else progress(variant), **solve_options)

    return Comparison({v: run(v) for v in variants})
