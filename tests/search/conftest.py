"""Problems of the search tests: factory20-open and factory20 under random overrides."""

from __future__ import annotations

import numpy as np
import pytest

from jaxga.evaluate import evaluate_indices, penalised_cost
from jaxga.penalty import violation_weight
from jaxga.overrides import with_overrides
from jaxga.params import params_from_scenario

OVERRIDES = [{}, {"speed": 1.5, "penalty_scale": 2.0}, {"service": 20.0, "fleet": 2.0},
             {"speed": 0.5, "energy_scale": 3.0}, {"fixed": 10.0, "speed": 3.0}]


def problems(scenario, rng, count):
    """``count`` (distances, float64 params) pairs of ``scenario`` under random overrides,
    every other one with relaxed tolerance windows so that feasible routes occur too, and
    every third with random loads and a capacity of a third of their sum."""
    import jaxga

    distances = jaxga.flight_map(scenario).distances
    base = params_from_scenario(scenario)
    out = []
    for k in range(count):
        params = with_overrides(base, OVERRIDES[rng.integers(len(OVERRIDES))])
        if k % 2:
            params = params.replace(tolerance_start=np.zeros_like(params.tolerance_start),
                                    tolerance_end=params.tolerance_end + 900.0)
        if k % 3 == 2:
            load = rng.integers(0, 10, params.load.shape).astype(np.float64)
            params = params.replace(load=load, capacity=np.float64(max(load.sum() / 3, 1.0)))
        out.append((distances, params))
    return out


def oracle(distances, params, routes, policy, ids):
    """The oracle's penalised cost of ``routes`` (lists of node indices 1..n)."""
    plan = evaluate_indices(distances, params, routes, policy=policy, ids=ids)
    return penalised_cost(plan, distances, params)


def route_oracle(distances, params, route, policy, ids):
    """The oracle's penalised cost of one route (node indices 1..n) alone: the plan's cost
    without the "unvisited" entries of the points other routes would serve (0 if empty)."""
    if not route:
        return 0.0
    p = params.replace(**params.arrays())
    unvisited = len(ids) - 1 - len(route)
    return (oracle(distances, params, [route], policy, ids)
            - 2.0 * float(violation_weight(np, distances, p)) * unvisited)


def rows_of(routes) -> list[list[int]]:
    """A padded (R, L) solution as lists of node indices, empty rows dropped."""
    return [[int(x) for x in row if x > 0] for row in np.asarray(routes) if (row > 0).any()]


@pytest.fixture(scope="session")
def scenarios(open20, factory20):
    """The two 20-point scenarios."""
    return {"factory20-open": open20, "factory20": factory20}
