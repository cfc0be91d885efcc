"""The adaptive penalty of infeasibility of the memetic search with an infeasible
subpopulation (Vidal et al. 2012, section 3.5; docs/algorithm.md).

The engine's own penalty (:mod:`jaxga.penalty`) is a big-M: every infeasible plan costs more
than every feasible one, so a search under it never crosses a plan that breaks a window or a
battery, and a plan with a UAV fewer is often reachable only across such plans. The relaxed
search prices each violation at a run's adaptive ``penalty`` (yuan) instead, plus
``penalty`` per unit of its size: a tolerance width (the points' mean ``E - S``) of start
outside its window, the battery's or the capacity's excess fraction, a UAV above the fleet.
Under ``wait`` its schedule also warps time: a start past its tolerance window counts from
the window's end for the points after it (HGS-TW's time warp), so that one late point does
not make the rest of its route late. After each generation the penalty rises where fewer
than :data:`TARGET` of the children came out feasible and falls where more did (HGS's
rule), within ``[FLOOR * weight, weight]``.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..ga.instance import Instance
from .timing import solution_cost

# HGS-CVRP's target share of feasible children, its factors of change and its dead band
# around the target.
TARGET = 0.2
RISE, FALL = 1.2, 0.85
BAND = 0.05
# The penalty's floor per weight: low enough that a violation may cost less than a UAV's
# fixed cost (on the 100-point generated factory the children stay mostly feasible down to
# a few hundredths of a yuan).
FLOOR = 1e-7


class Terms(NamedTuple):
    """The parts of a solution's cost that the two subpopulations rank by."""

    objective: jax.Array  # () float32 the plan's relaxed cost without infeasibility, yuan
    violation: jax.Array  # () float32 violations and their sizes, relaxed units (0: feasible)
    full: jax.Array       # () float32 penalised cost under the engine's own (big-M) penalty


def relaxed(inst: Instance, penalty: jax.Array, policy: str) -> Instance:
    """``inst`` with infeasibility priced at ``penalty`` yuan per violation and per unit of
    its size (window excess in tolerance widths), and time warped under ``wait``."""
    width = (inst.tolerance_end - inst.tolerance_start)[1:].mean()
    return inst._replace(weight=penalty, horizon=jnp.maximum(width, 1.0),
                         warp=jnp.ones((), bool) if policy == "wait" else None)


def initial_penalty(inst: Instance) -> jax.Array:
    """() float32 a run's first penalty: the fixed cost of a UAV, which a plan with a UAV fewer
    saves, within the bounds of :func:`updated_penalty`."""
    return jnp.clip(inst.params.fixed, FLOOR * inst.weight, inst.weight)


def updated_penalty(penalty: jax.Array, feasible_share: jax.Array,
                    inst: Instance) -> jax.Array:
    """The penalty after a generation whose children came out feasible in ``feasible_share``."""
    factor = jnp.where(feasible_share < TARGET - BAND, RISE,
                       jnp.where(feasible_share > TARGET + BAND, FALL, 1.0))
    return jnp.clip(penalty * factor, FLOOR * inst.weight, inst.weight)


def feasible(violation: jax.Array) -> jax.Array:
    """Whether solutions of these relaxed violations (:func:`violation`) break nothing (a
    violation counts at least 1)."""
    return violation < 0.5


def violation(routes: jax.Array, inst: Instance, policy: str) -> tuple[jax.Array, jax.Array]:
    """(relaxed cost without infeasibility, violations in the relaxed units) of a solution
    (R, L): its cost under :func:`relaxed` at weight 0, and at ``inst.weight`` less that,
    divided by the weight (exactly 0 for a feasible plan, at least 1 less float32 rounding
    relative to the weight for another: the weight exceeds every feasible cost, so the
    difference is never lost in the cost's own rounding)."""
    objective = solution_cost(routes, relaxed(inst, jnp.zeros_like(inst.weight), policy), policy)
    weighted = solution_cost(routes, relaxed(inst, inst.weight, policy), policy)
    return objective, (weighted - objective) * (1.0 / inst.weight)


def terms(routes: jax.Array, inst: Instance, policy: str) -> Terms:
    """The :class:`Terms` of a solution (R, L): :func:`violation`'s and its cost under
    ``inst``'s own weight."""
    return Terms(*violation(routes, inst, policy), solution_cost(routes, inst, policy))
