"""Route removal by the ejection pool against the oracle."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxga
from jaxga.evaluate import evaluate_indices
from jaxga.ga.instance import make_instance
from jaxga.overrides import with_overrides
from jaxga.params import params_from_scenario
from jaxga.search.pool import (REACH, _Budget, _exchanges, _placements, _Pool, remove_route,
                               removed)
from jaxga.search.routes import lengths
from jaxga.search.timing import route_costs_and_penalties
from tests.search.conftest import oracle, route_oracle, rows_of
from tests.search.test_eject import MAX_ROUTES, SLOTS, _programs, _solutions


def test_removed_moves_the_rest_one_slot_back():
    row = jnp.array([3, 5, 7, 0], jnp.int32)
    for slot, expected in [(0, [5, 7, 0, 0]), (1, [3, 7, 0, 0]), (2, [3, 5, 0, 0])]:
        np.testing.assert_array_equal(removed(row, slot), expected)


def _wide_tolerances(scenario):
    """(params, instance) of ``scenario`` with wide tolerance windows (many places fit): its
    agreed windows, then agreed windows a fifth as wide with their breaks priced low (many
    places late)."""
    distances = jaxga.flight_map(scenario).distances
    for penalty_scale, narrow in [(1.0, 1.0), (1e-4, 0.2)]:
        params = with_overrides(params_from_scenario(scenario), {"penalty_scale": penalty_scale})
        params = params.replace(
            tolerance_start=np.zeros_like(params.tolerance_start),
            tolerance_end=params.tolerance_end + 900.0,
            window_end=params.window_start + narrow * (params.window_end - params.window_start))
        yield params, make_instance(distances, params)


def _priced_by_oracle(scenario, params, policy):
    """(cost, window penalties) of one route (node indices) by the oracle, memoised."""
    distances, ids, prices = jaxga.flight_map(scenario).distances, scenario.node_ids, {}

    def price(route):
        if tuple(route) not in prices:
            plan = evaluate_indices(distances, params, [route], policy=policy, ids=ids)
            prices[tuple(route)] = (route_oracle(distances, params, route, policy, ids),
                                    plan.costs["penalty"]) if route else (0.0, 0.0)
        return prices[tuple(route)]
    return price


@pytest.mark.parametrize("policy", ["wait", "flexible"])
def test_an_emptied_pool_leaves_a_feasible_cheaper_plan_of_a_route_fewer(scenarios, policy):
    """Every point stays served once and no spare row opens; where the pool of a feasible
    plan empties, the plan has a route fewer, still breaks nothing and costs less than
    before, by the oracle (the budget); where it does not, its last points are placed all
    the same."""
    rng = np.random.default_rng(11)
    remove = jax.jit(jax.vmap(lambda r, k, inst: remove_route(r, k, inst, policy, 60),
                              in_axes=(0, 0, None)))
    scenario = scenarios["factory20-open"]
    emptied = 0
    for distances, params, inst, routes in _solutions(scenario, policy, rng):
        keys = jax.random.split(jax.random.PRNGKey(int(rng.integers(1 << 30))), len(routes))
        out, left = jax.tree.map(np.asarray, remove(jnp.asarray(routes), keys, inst))
        for before, after, rest in zip(routes, out, left):
            assert sorted(x for x in after.ravel() if x) == list(range(1, 21))
            used_before = np.asarray(lengths(jnp.asarray(before))) > 0
            assert not ((np.asarray(lengths(jnp.asarray(after))) > 0) & ~used_before).any()
            assert (after > 0).sum(axis=1).max() <= SLOTS
            ids = scenario.node_ids
            cost_before = oracle(distances, params, rows_of(before), policy, ids)
            if rest == 0 and used_before.sum() > 1 and cost_before < float(inst.weight):
                cost_after = oracle(distances, params, rows_of(after), policy, ids)
                assert len(rows_of(after)) == len(rows_of(before)) - 1
                assert cost_after < float(inst.weight)  # feasible
                assert cost_after < cost_before
                emptied += 1
    assert emptied > 2


def test_a_placement_keeps_the_window_penalties_where_it_can(scenarios):
    """A point taken out of a plan (factory20-open's optimal plan, split random tours) goes, by
    the oracle's prices, to the position of least added cost among those that keep its
    route feasible, the plan under the budget's cost and its window penalties at or under
    the budget's, where there are any, else among those that keep the route feasible and
    the plan under the budget's cost; a closed row never takes it. Both kinds of case
    occur. (Here the cheapest fitting position was always within the penalty budget where
    any fitting one was, so this test cannot tell the preference from its absence;
    docs/algorithm.md gives its effect on generated factories of 100 points.)"""
    policy, rng = "wait", np.random.default_rng(5)
    place = jax.jit(lambda pool, node, closed, inst, budget: _placements(
        pool, node, closed, inst, policy, budget)[::3])
    priced = jax.jit(lambda r, inst: route_costs_and_penalties(r, inst, policy))
    scenario = scenarios["factory20-open"]
    optimum = [[2, 16, 18, 8, 17], [14, 5, 11, 19, 7, 10, 20, 1], [15, 12, 6, 9, 3, 4, 13], [], []]
    split_tours = _programs(policy)[0]
    within = only_penalised = 0  # cases with a fitting position within the penalties, without
    for params, inst in _wide_tolerances(scenario):
        weight = float(inst.weight)
        tours = jnp.asarray(np.stack([rng.permutation(20) for _ in range(8)]), jnp.int32)
        split = np.asarray(split_tours(tours, inst))

        oracle_of = _priced_by_oracle(scenario, params, policy)

        # closed: the point's own row (where the pool comes from), or a random one
        cases = [(optimum, node, own) for node in range(1, 21) for own in (True, False)] + [
            ([[x for x in row if x > 0] for row in solution], int(rng.integers(1, 21)), False)
            for solution in split]
        for plan, node, own in cases:
            taken = [[x for x in row if x != node] for row in plan]
            padded = np.array([row + [0] * (SLOTS - len(row)) for row in taken], np.int32)
            closed = np.arange(MAX_ROUTES + 1) == (
                next(q for q, row in enumerate(plan) if node in row) if own
                else rng.integers(MAX_ROUTES + 1))
            prices = [oracle_of(row) for row in taken]
            plan_cost = sum(c for c, _ in prices)
            plan_penalty = sum(p for _, p in prices)
            budget_cost = plan_cost + float(rng.uniform(0.0, 300.0))
            options = []  # (added cost, fits, plan's penalties, row, slot) of each position
            for q, row in enumerate(taken):
                if closed[q] or not row or len(row) >= SLOTS:
                    continue
                for j in range(len(row) + 1):
                    cost, penalty = oracle_of(row[:j] + [node] + row[j:])
                    total = plan_cost - prices[q][0] + cost
                    options.append((cost - prices[q][0], cost < weight and total < budget_cost,
                                    plan_penalty - prices[q][1] + penalty, q, j))
                    if min(abs(cost - weight), abs(total - budget_cost)) < 1e-2:
                        options = None  # too close to a bound for float32 to tell
                        break
                if options is None:
                    break
            if not options:
                continue
            # a budget of window penalties between the plan's and its most with the point,
            # often near the plan's
            budget_penalty = plan_penalty + float(rng.uniform()) ** 3 * (
                max(o[2] for o in options) - plan_penalty)
            if min(abs(o[2] - budget_penalty) for o in options) < 1e-2:
                continue
            options = [(added, fits, penalties <= budget_penalty, q, j)
                       for added, fits, penalties, q, j in options]
            costs, penalties = priced(jnp.asarray(padded), inst)
            pool = _Pool(jnp.asarray(padded), costs, penalties, jnp.zeros(20, jnp.int32),
                         jnp.zeros((), jnp.int32), jnp.zeros(21, jnp.int32),
                         jnp.zeros((), jnp.int32))
            budget = _Budget(jnp.float32(budget_cost), jnp.float32(budget_penalty))
            out, feasible = place(pool, jnp.int32(node), jnp.asarray(closed), inst, budget)
            fitting = [o for o in options if o[1]]
            assert bool(feasible) == bool(fitting)
            if not fitting:
                continue
            calm = [o for o in fitting if o[2]]
            wanted = calm or fitting
            row, slot = (int(x[0]) for x in np.nonzero(np.asarray(out) == node))
            chosen = [o for o in options if (o[3], o[4]) == (row, slot)]
            assert chosen and chosen[0] in wanted
            assert chosen[0][0] <= min(o[0] for o in wanted) + 1e-3
            within += bool(calm)
            only_penalised += not calm
    assert within > 0 and only_penalised > 0


def test_an_exchange_ejects_near_points_by_the_oracles_rule(scenarios):
    """The pool's point enters a route in exchange for one of its points, or two consecutive
    ones where no single one will do, the first within REACH slots of where it enters: among the
    exchanges that keep the route feasible and the plan under the budget's cost (first those
    that keep its window penalties at or under the budget's), one whose ejected points have
    failed least often, then the one of least added cost, by the oracle's prices; the other
    rows stay as they were. Plans of two long routes (19 points) put some ejections out of
    reach, and in some cases the rule over every point of the route would choose another
    exchange; in half of the cases the budget lies where only pairs keep the plan under it,
    so both kinds are chosen."""
    policy, rng = "wait", np.random.default_rng(8)
    exchange = jax.jit(lambda pool, node, closed, inst, budget: _exchanges(
        pool, node, closed, inst, policy, budget))
    priced = jax.jit(lambda r, inst: route_costs_and_penalties(r, inst, policy))
    scenario = scenarios["factory20-open"]
    kinds = set()  # how many points the chosen exchanges ejected
    beyond = 0  # cases where the rule over every point of the route chooses otherwise
    for params, inst in _wide_tolerances(scenario):
        weight = float(inst.weight)
        oracle_of = _priced_by_oracle(scenario, params, policy)

        for case in range(12):
            node = int(rng.integers(1, 21))
            tour = [int(x) + 1 for x in rng.permutation(20) if x + 1 != node]
            cut = int(rng.integers(7, 13))
            taken = [tour[:cut], tour[cut:], [], [], []]
            route_prices = [oracle_of(row) for row in taken]
            plan_cost = sum(c for c, _ in route_prices)
            plan_penalty = sum(p for _, p in route_prices)
            failed = rng.integers(0, 3, 21)
            failed[0] = 0  # no node
            # (added cost, feasible, plan's penalties, hardness, row, route, ejected) of each
            # exchange, within reach and beyond
            options, farther = [], []
            for q, row in enumerate(taken[:2]):
                for j in range(min(len(row), SLOTS - 1) + 1):  # a full route: not after it
                    grown = row[:j] + [node] + row[j:]
                    for at in range(len(grown)):
                        for out in ([at], [at, at + 1]):
                            if j in out or out[-1] >= len(grown):
                                continue
                            rest = [x for k, x in enumerate(grown) if k not in out]
                            cost, penalty = oracle_of(rest)
                            (options if abs(at - j) <= REACH else farther).append((
                                cost - route_prices[q][0], cost < weight,
                                plan_penalty - route_prices[q][1] + penalty,
                                int(failed[[grown[k] for k in out]].sum()), q, rest, len(out)))
            feasible = [o for o in options if o[1]]
            if not feasible:
                continue
            # the plan's added cost bounded near its least, in every other case between
            # the cheapest pair's and the cheapest single's, so that only pairs fit
            least = [min([o[0] for o in feasible if o[6] == k] or [np.inf]) for k in (1, 2)]
            low, high = (least[1], least[0]) if case % 2 and least[1] < least[0] else (
                min(least), min(least) + 30.0)
            budget_cost = plan_cost + float(rng.uniform(low, min(high, low + 30.0)))
            budget_penalty = plan_penalty + float(rng.uniform()) ** 3 * (
                max(o[2] for o in options) - plan_penalty)
            if (min(abs(plan_cost + o[0] - budget_cost) for o in options) < 1e-2
                    or min(abs(o[2] - budget_penalty) for o in options) < 1e-2
                    or min(abs(o[0] + route_prices[o[4]][0] - weight) for o in options) < 1e-2):
                continue  # too close to a bound for float32 to tell
            padded = np.array([row + [0] * (SLOTS - len(row)) for row in taken], np.int32)
            costs, penalties = priced(jnp.asarray(padded), inst)
            pool = _Pool(jnp.asarray(padded), costs, penalties, jnp.zeros(20, jnp.int32),
                         jnp.zeros((), jnp.int32), jnp.asarray(failed, jnp.int32),
                         jnp.zeros((), jnp.int32))
            budget = _Budget(jnp.float32(budget_cost), jnp.float32(budget_penalty))
            closed = np.arange(MAX_ROUTES + 1) == 2
            routes, new_costs, new_penalties, ejected, found = jax.tree.map(np.asarray, exchange(
                pool, jnp.int32(node), jnp.asarray(closed), inst, budget))

            def wanted_among(candidates):  # the exchanges the rule may choose
                fitting = [o for o in candidates if o[1] and plan_cost + o[0] < budget_cost]
                fitting = [o for o in fitting if o[6] == 1] or fitting
                wanted = [o for o in fitting if o[2] <= budget_penalty] or fitting
                return [o for o in wanted if o[3] == min(w[3] for w in wanted)]

            wanted = wanted_among(options)
            assert bool(found) == bool(wanted)
            if not wanted:
                continue
            everywhere = wanted_among(options + farther)
            beyond += min(o[0] for o in everywhere) < min(o[0] for o in wanted) - 1e-3 or (
                everywhere[0][3] != wanted[0][3] or everywhere[0][6] != wanted[0][6])
            row = int(np.nonzero((routes == node).any(axis=1))[0][0])
            chosen = [o for o in options if (o[4], o[5]) == (row, rows_of(routes[row:row + 1])[0])]
            assert chosen and chosen[0] in wanted
            assert chosen[0][0] <= min(o[0] for o in wanted) + 1e-3
            assert sorted(x for x in ejected if x) == sorted(set(taken[row]) - set(chosen[0][5]))
            np.testing.assert_allclose(new_costs[row], oracle_of(chosen[0][5])[0], rtol=1e-5)
            np.testing.assert_allclose(new_penalties[row], oracle_of(chosen[0][5])[1],
                                       rtol=1e-5, atol=1e-4)
            others = np.arange(MAX_ROUTES + 1) != row
            np.testing.assert_array_equal(routes[others], padded[others])
            kinds.add(chosen[0][6])
    assert kinds == {1, 2} and beyond > 0
