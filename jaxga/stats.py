"""Multi-seed statistics: summaries over runs, confidence intervals, success rates."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np
from scipy import stats as scipy_stats


def mean_ci(values: Sequence[float], level: float = 0.95) -> tuple[float, float, float]:
    """Mean and the two ends of its Student-t confidence interval.

    Examples:
        >>> m, lo, hi = mean_ci([300.0, 302.0, 304.0])
        >>> m, round(lo, 2), round(hi, 2)
        (302.0, 297.03, 306.97)
    """
    x = np.asarray(values, dtype=float)
    mean = float(x.mean())
    if len(x) < 2:
        return mean, float("nan"), float("nan")
    half = float(scipy_stats.t.ppf((1 + level) / 2, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x)))
    return mean, mean - half, mean + half


def success_rate(costs: Sequence[float], target: float, *, rel: float = 1e-3) -> float:
    """Share of runs whose cost is within ``rel`` (relative) of ``target`` or below it."""
    x = np.asarray(costs, dtype=float)
    return float(np.mean(x <= target * (1 + rel)))


def summarise(costs: Sequence[float], uavs: Sequence[int], feasible: Sequence[bool] | None = None
              ) -> dict:
    """The summary of a setting (docs/cli.md): mean, std, best and worst cost, and UAV counts (as a
    mapping of the count to the number of runs that used it), plus the feasible share."""
    x = np.asarray(costs, dtype=float)
    mean, lo, hi = mean_ci(x)
    summary = {
        "mean_cost": mean,
        "std_cost": float(x.std(ddof=1)) if len(x) > 1 else 0.0,
        "best_cost": float(x.min()),
        "worst_cost": float(x.max()),
        "median_cost": float(np.median(x)),
        "ci95_cost": [lo, hi],
        "uavs": {str(k): v for k, v in sorted(Counter(int(u) for u in uavs).items())},
    }
    if feasible is not None:
        summary["feasible_share"] = float(np.mean(np.asarray(feasible, dtype=bool)))
    return summary
