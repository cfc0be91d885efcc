"""The flexible policy's exact start times: against an LP, earliest, and never worse than wait."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from jaxga.evaluate import _flexible_starts, evaluate, window_penalty
from jaxga.scenario_io import scenario_from_document


def _random_route(rng):
    m = int(rng.integers(1, 9))
    offsets = np.cumsum(rng.uniform(5, 80, m))
    s = rng.uniform(0, 500, m)
    e = s + rng.uniform(0, 100, m)
    soft = rng.uniform(size=m) > 0.3  # the others are hard: tolerance = window
    S = np.maximum(s - rng.uniform(0, 80, m) * soft, 0)
    E = e + rng.uniform(0, 80, m) * soft
    return offsets, s, e, S, E, rng.uniform(0.01, 2), rng.uniform(1, 30)


def _lp(offsets, s, e, S, E, t1, t2, *, penalty_cap=None):
    """Starts b, early u, late w: min penalty (or, with a cap, min sum b at that penalty)."""
    m = len(offsets)
    rows, rhs = [], []
    for k in range(m):
        rows.append(np.eye(3 * m)[k] * -1 - np.eye(3 * m)[m + k]); rhs.append(-s[k])
        rows.append(np.eye(3 * m)[k] - np.eye(3 * m)[2 * m + k]); rhs.append(e[k])
        if k:
            rows.append(np.eye(3 * m)[k - 1] - np.eye(3 * m)[k])
            rhs.append(-(offsets[k] - offsets[k - 1]))
    penalty = np.concatenate([np.zeros(m), np.full(m, t1), np.full(m, t2)])
    objective = penalty
    if penalty_cap is not None:
        rows.append(penalty); rhs.append(penalty_cap)
        objective = np.concatenate([np.ones(m), np.zeros(2 * m)])
    bounds = [(max(S[0], offsets[0]), E[0])] + [(S[k], E[k]) for k in range(1, m)]
    return linprog(objective, A_ub=np.array(rows), b_ub=np.array(rhs),
                   bounds=bounds + [(0, None)] * (2 * m), method="highs")


def test_exact_against_linear_programming():
    """On 2000 random routes (hard points included) the DP's penalty equals the LP optimum,
    its schedule is valid, it is the earliest optimal one, and infeasibility agrees."""
    rng = np.random.default_rng(0)
    feasible = 0
    for _ in range(2000):
        offsets, s, e, S, E, t1, t2 = route = _random_route(rng)
        starts = _flexible_starts(*route)
        lp = _lp(*route)
        if starts is None:
            assert lp.status == 2
            continue
        feasible += 1
        assert lp.status == 0
        assert starts[0] >= offsets[0] - 1e-9
        assert np.all(np.diff(starts) >= np.diff(offsets) - 1e-9)
        assert np.all((starts >= S - 1e-9) & (starts <= E + 1e-9))
        penalty = window_penalty(starts, s, e, t1, t2).sum()
        assert penalty == pytest.approx(lp.fun, abs=1e-7)
        earliest = _lp(*route, penalty_cap=lp.fun + 1e-9)
        assert starts.sum() <= earliest.fun + 1e-6
    assert feasible > 300


def test_flexible_never_worse_than_wait(open20):
    """Any route's flexible penalty is at most its wait penalty; on the paper's routes it is
    strictly lower (starting early to avoid point 8's lateness)."""
    routes = [[2, 16, 6, 3, 4, 13], [14, 5, 11, 19, 7, 18, 8, 10, 17], [15, 12, 9, 20, 1]]
    wait = evaluate(open20, routes, policy="wait", with_paths=False)
    flexible = evaluate(open20, routes, policy="flexible", with_paths=False)
    assert flexible.feasible and flexible.costs["penalty"] < wait.costs["penalty"]
    assert flexible.distance == wait.distance
    early = [v for r in flexible.routes for v in r.schedule if v.early > 0]
    assert early and all(v.penalty == pytest.approx(0.167 * v.early) for v in early)
    rng = np.random.default_rng(1)
    for _ in range(30):
        order = rng.permutation(20) + 1
        cuts = np.sort(rng.choice(np.arange(1, 20), 3, replace=False))
        split = [list(part) for part in np.split(order, cuts)]
        w = evaluate(open20, split, policy="wait", with_paths=False)
        f = evaluate(open20, split, policy="flexible", with_paths=False)
        if w.feasible:
            assert f.feasible and f.costs["penalty"] <= w.costs["penalty"] + 1e-9


def test_infeasible_flexible_route_falls_back_to_wait(tiny_document):
    """A route that fits no tolerance schedule is scheduled as under wait, and is infeasible."""
    tiny_document["points"][1]["window"] = [12, 13]
    tiny_document["points"][1]["tolerance"] = [12, 13]
    s = scenario_from_document(tiny_document)
    flexible = evaluate(s, [[1, 2], [3]], policy="flexible", with_paths=False)
    wait = evaluate(s, [[1, 2], [3]], policy="wait", with_paths=False)
    assert not flexible.feasible
    assert [v.start for v in flexible.routes[0].schedule] == [v.start for v in wait.routes[0].schedule]
