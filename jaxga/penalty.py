"""The infeasibility penalty that lets the GA rank plans that may not be flown (docs/algorithm.md).

A violation (a start outside its tolerance window, a route over its battery or its capacity,
a fleet over its size) adds ``weight`` plus ``weight`` times its size: seconds outside the
window divided by ``horizon``, the battery's or the capacity's excess fraction, the number of
UAVs above the fleet size.
``weight`` exceeds a bound on the cost of any feasible plan under the run's own parameters,
so every infeasible plan ranks below every feasible one under any sweep setting, and among
infeasible plans the nearer ones rank higher.

The functions take the array module (``numpy`` or ``jax.numpy``) so that the NumPy oracle and
the JAX engine share one definition.
"""

from __future__ import annotations


def feasible_cost_bound(xp, distances, params):
    """An upper bound on the cost C of any feasible plan, yuan.

    With K <= T UAVs, at most n + T legs of at most ``max(d)`` metres each, every inspection
    billed, and every start inside its tolerance window (so each penalty is at most
    ``max(theta1 (s - S), theta2 (E - e))``); with several UAV types, each at the dearest
    type's rates.
    """
    n = params.service.shape[-1]
    legs = (n + params.fleet) * distances.max()
    worst_window = xp.maximum(
        params.early_per_s * (params.window_start - params.tolerance_start),
        params.late_per_s * (params.tolerance_end - params.window_end),
    ).sum()
    fixed, flight, hover = (_dearest(xp, params, k) for k in ("fixed", "flight_per_m",
                                                              "hover_per_s"))
    return fixed * params.fleet + flight * legs + hover * params.service.sum() + worst_window


def _dearest(xp, params, name):
    """A cost rate of ``params``: with several UAV types (``params.vehicles``), the largest
    of theirs."""
    if params.vehicles is None:
        return getattr(params, name)
    return xp.max(getattr(params.vehicles, name), axis=-1)


def violation_weight(xp, distances, params):
    """Yuan added per violation and per unit of violation size."""
    return feasible_cost_bound(xp, distances, params) + 1.0


def horizon(xp, params):
    """The time scale (seconds, at least 1) by which window excess is divided."""
    return xp.maximum(params.tolerance_end.max(), 1.0)
