"""The infeasible subpopulation: its adaptive penalty, the relaxed schedule's time warp, and
survivor selection by kind."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from jaxga.ga.instance import make_instance
from jaxga.ga.routes import empty_route, extend, stops_from
from jaxga.params import params_from_scenario
from jaxga.search.survivors import grouped_survivors
from jaxga.search.penalty import FALL, FLOOR, RISE, relaxed, terms, updated_penalty


@pytest.fixture(scope="module")
def instance(scenarios):
    import jaxga

    scenario = scenarios["factory20-open"]
    return make_instance(jaxga.flight_map(scenario).distances, params_from_scenario(scenario))


def _clock_after(inst, nodes):
    route, previous = empty_route(), 0
    for node in nodes:
        route = extend(route, stops_from(jnp.int32(previous), jnp.int32(node), inst), inst)
        previous = node
    return float(route.clock)


def test_the_relaxed_schedule_counts_a_late_start_from_its_window_end(instance):
    """Under the relaxed penalty a point reached after its tolerance window ends is served
    from the window's end on (time warp), so the points after it are not delayed by it; the
    full penalty's schedule keeps the late start."""
    a, b = 3, 7
    late = instance._replace(tolerance_end=instance.tolerance_end.at[a].set(1.0),
                             window_end=instance.window_end.at[a].set(1.0))
    arrival = max(float(late.travel[0, a]), float(late.window_start[a]))
    full = _clock_after(late, [a])
    assert full == pytest.approx(arrival + float(late.service[a]))
    warped = _clock_after(relaxed(late, jnp.float32(1.0), "wait"), [a])
    assert warped == pytest.approx(1.0 + float(late.service[a]))
    assert (_clock_after(relaxed(late, jnp.float32(1.0), "wait"), [a, b])
            < _clock_after(late, [a, b]))
    # Within the timing slack a start is not late: it keeps its own time.
    slack = instance._replace(tolerance_end=instance.tolerance_end.at[a].set(arrival - 5e-4),
                              window_end=instance.window_end.at[a].set(arrival - 5e-4))
    assert _clock_after(relaxed(slack, jnp.float32(1.0), "wait"), [a]) == _clock_after(slack, [a])
    assert relaxed(late, jnp.float32(1.0), "flexible").warp is None


def test_a_feasible_plan_has_no_relaxed_violation_and_its_own_cost(instance):
    """The terms of a feasible plan: no violation, its relaxed cost and its full cost equal;
    an infeasible plan has at least one violation and a full cost above the weight."""
    plan = jnp.zeros((5, 20), jnp.int32)
    routes = [[2, 16, 18, 8, 17], [14, 5, 11, 19, 7, 10, 20, 1], [15, 12, 6, 9, 3, 4, 13]]
    for r, route in enumerate(routes):
        plan = plan.at[r, :len(route)].set(jnp.asarray(route))
    ok = terms(plan, instance, "wait")
    assert float(ok.violation) == 0.0
    assert float(ok.objective) == pytest.approx(float(ok.full), rel=1e-6)
    assert float(ok.full) == pytest.approx(302.2325, abs=1e-3)
    crowded = jnp.zeros((5, 20), jnp.int32).at[0].set(jnp.arange(1, 21))
    bad = terms(crowded, instance, "wait")
    assert float(bad.violation) >= 1.0 and float(bad.full) > float(instance.weight)
    # Costs of millions of yuan (a hierarchical fixed cost) keep the count of violations.
    dear = make_instance(instance.distances, instance.params.replace(fixed=jnp.float32(5e6)))
    for routes in (plan, crowded):
        assert float(terms(routes, dear, "wait").violation) == pytest.approx(
            float(terms(routes, instance, "wait").violation), rel=1e-3, abs=1e-6)


def test_the_penalty_rises_below_the_feasible_target_and_falls_above_it(instance):
    """HGS's rule, within the weight and its floor."""
    weight = float(instance.weight)
    start = jnp.float32(100.0)
    assert float(updated_penalty(start, jnp.float32(0.0), instance)) == pytest.approx(100 * RISE)
    assert float(updated_penalty(start, jnp.float32(1.0), instance)) == pytest.approx(100 * FALL)
    assert float(updated_penalty(start, jnp.float32(0.2), instance)) == 100.0
    assert float(updated_penalty(jnp.float32(weight), jnp.float32(0.0), instance)) == weight
    floor = FLOOR * weight
    assert float(updated_penalty(jnp.float32(floor), jnp.float32(1.0), instance)) == (
        pytest.approx(floor))


def _successors(m, n, rng):
    return jnp.asarray(np.stack([np.concatenate([[0], rng.permutation(n + 1)[:n]])
                                 for _ in range(m)]), jnp.int32)


def test_survivors_are_chosen_by_kind():
    """The feasible quota goes to feasible individuals by cost, the infeasible quota to
    infeasible ones by relaxed cost (not by full cost), the best of each first; a kind with
    too few fills with the other's next best; absent individuals (infinite cost) never
    survive; with no feasible plan, the least full cost survives first."""
    rng = np.random.default_rng(0)
    succ = _successors(8, 12, rng)
    cost = jnp.array([5.0, 1.0, 900.0, 800.0, 3.0, jnp.inf, 700.0, 2.0])
    relaxed_cost = jnp.array([5.0, 1.0, 0.5, 4.0, 3.0, 0.0, 1.5, 2.0])
    feasible = cost < 100
    keep = np.asarray(grouped_survivors(cost, relaxed_cost, feasible, succ, (3, 1)))
    assert keep[0] == 1 and set(keep[:3]) <= {0, 1, 4, 7} and keep[3] == 2
    keep = np.asarray(grouped_survivors(cost, relaxed_cost, feasible, succ, (1, 3)))
    assert keep[0] == 1 and keep[1] == 2 and sorted(keep[1:]) == [2, 3, 6]
    # Only one infeasible individual present: the feasible ones fill the place left.
    few = jnp.array([5.0, 1.0, 900.0, 4.0, 3.0, jnp.inf, 6.0, 2.0])
    keep = np.asarray(grouped_survivors(few, relaxed_cost, few < 100, succ, (2, 2)))
    assert len(set(keep)) == 4 and 2 in keep and 5 not in keep and keep[0] == 1
    # No feasible plan: the infeasible one of least full cost first, though not least relaxed.
    none = jnp.array([950.0, 910.0, 900.0, 990.0, 930.0, jnp.inf, 970.0, 920.0])
    keep = np.asarray(grouped_survivors(none, relaxed_cost, none < 100, succ, (2, 2)))
    assert keep[0] == 2 and len(set(keep)) == 4 and 5 not in keep
    keep = np.asarray(grouped_survivors(none, relaxed_cost.at[2].set(9.0), none < 100, succ,
                                        (2, 1)))
    assert keep[0] == 2 and len(set(keep)) == 3
