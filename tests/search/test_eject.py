"""Route ejection against the oracle."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxga.ga.decode import split_optimal
from jaxga.ga.instance import make_instance
from jaxga.search.eject import cheapest_insertion, eject_smallest, inserted
from jaxga.search.routes import from_split, lengths
from jaxga.search.timing import route_costs
from tests.search.conftest import problems, route_oracle, rows_of

MAX_ROUTES, SLOTS = 4, 12


def test_inserted_moves_the_rest_one_slot_on():
    row = jnp.array([3, 5, 0, 0], jnp.int32)
    for position, expected in [(0, [7, 3, 5, 0]), (1, [3, 7, 5, 0]), (2, [3, 5, 7, 0])]:
        np.testing.assert_array_equal(inserted(row, position, 7), expected)


@functools.cache
def _programs(policy):
    def split(tour, inst):
        starts = split_optimal(tour, inst, policy, MAX_ROUTES, max_points=SLOTS).starts
        return from_split(tour, starts, MAX_ROUTES + 1, SLOTS)

    def insert(routes, node, open_rows, last_resort, inst):
        return cheapest_insertion(routes, route_costs(routes, inst, policy), node, open_rows,
                                  last_resort, inst, policy)

    return (jax.jit(jax.vmap(split, in_axes=(0, None))),
            jax.jit(jax.vmap(insert, in_axes=(0, 0, 0, 0, None))),
            jax.jit(jax.vmap(lambda r, inst: eject_smallest(r, inst, policy),
                             in_axes=(0, None))))


def _solutions(scenario, policy, rng):
    """Per problem: (distances, params, instance, (8, R, L) split random tours)."""
    split = _programs(policy)[0]
    for distances, params in problems(scenario, rng, 2):
        inst = make_instance(distances, params)
        tours = jnp.asarray(np.stack([rng.permutation(20) for _ in range(8)]), jnp.int32)
        yield distances, params, inst, np.asarray(split(tours, inst))


@pytest.mark.parametrize("policy", ["wait", "flexible"])
def test_cheapest_insertion_takes_the_oracles_cheapest_position(scenarios, policy):
    """A point taken out of a split random tour goes back where the oracle's added route cost
    is least (within float32 rounding) among the open rows with room that are not a last
    resort, or, when none is, among the last-resort rows; the returned route cost is the
    oracle's."""
    rng = np.random.default_rng(7)
    insert = _programs(policy)[1]
    for name in ("factory20-open", "factory20"):
        scenario = scenarios[name]
        ids = scenario.node_ids
        for distances, params, inst, routes in _solutions(scenario, policy, rng):
            nodes = rng.integers(1, 21, len(routes))
            taken = np.where(routes == nodes[:, None, None], 0, routes)
            taken = np.stack([[np.concatenate([r[r > 0], r[r == 0]]) for r in s] for s in taken])
            open_rows = rng.uniform(size=(len(routes), MAX_ROUTES + 1)) < 0.7
            own = (routes == nodes[:, None, None]).any(axis=2).argmax(axis=1)
            open_rows[np.arange(len(routes)), own] = True  # the point's own row has room
            last_resort = np.zeros_like(open_rows)
            last_resort[np.arange(len(routes)), own] = rng.uniform(size=len(routes)) < 0.5
            out_routes, out_costs = jax.tree.map(np.asarray, insert(
                jnp.asarray(taken), jnp.asarray(nodes, jnp.int32), jnp.asarray(open_rows),
                jnp.asarray(last_resort), inst))
            for before, after, costs, node, rows, resort in zip(
                    taken, out_routes, out_costs, nodes, open_rows, last_resort):
                room = rows & ((before > 0).sum(axis=1) < SLOTS)
                considered = room & ~resort if (room & ~resort).any() else room
                added = []
                for q in np.flatnonzero(considered):
                    route = [int(x) for x in before[q] if x]
                    if len(route) == SLOTS:
                        continue
                    base = route_oracle(distances, params, route, policy, ids)
                    for j in range(len(route) + 1):
                        grown = route[:j] + [int(node)] + route[j:]
                        added.append(route_oracle(distances, params, grown, policy, ids) - base)
                changed = np.flatnonzero((after != before).any(axis=1))
                assert len(changed) == 1 and considered[changed[0]]
                q = changed[0]
                route = [int(x) for x in after[q] if x]
                assert sorted(route) == sorted([int(x) for x in before[q] if x] + [int(node)])
                cost = route_oracle(distances, params, route, policy, ids)
                assert costs[q] == pytest.approx(cost, rel=3e-5, abs=1e-3)
                chosen = cost - route_oracle(distances, params, [int(x) for x in before[q] if x],
                                             policy, ids)
                assert chosen <= min(added) + 1e-4 * max(1.0, abs(cost))


@pytest.mark.parametrize("policy", ["wait", "flexible"])
def test_ejection_moves_the_smallest_route_and_keeps_every_point(scenarios, policy):
    """After ejection every point is served once, no spare row is opened, and the smallest
    route is empty (one route fewer) whenever the other routes have room for its points."""
    rng = np.random.default_rng(8)
    eject = _programs(policy)[2]
    emptied = 0
    for distances, params, inst, routes in _solutions(scenarios["factory20-open"], policy, rng):
        out = np.asarray(eject(jnp.asarray(routes), inst))
        for before, after in zip(routes, out):
            assert sorted(x for x in after.ravel() if x) == list(range(1, 21))
            size = np.asarray(lengths(jnp.asarray(before)))
            smallest = int(np.argmin(np.where(size > 0, size, SLOTS + 1)))
            used_before, used_after = size > 0, np.asarray(lengths(jnp.asarray(after))) > 0
            assert not (used_after & ~used_before).any()
            room = (SLOTS - size)[used_before].sum() - (SLOTS - size[smallest])
            if room >= size[smallest]:
                assert not after[smallest].any()
                assert len(rows_of(after)) == len(rows_of(before)) - 1
                emptied += 1
    assert emptied > 8


def test_screened_insertion_takes_the_cheapest_of_the_least_detours(scenarios, monkeypatch):
    """With more positions than it prices, an insertion prices those of least detour (the
    metres added between the point's neighbours, float32 as in the engine) and takes the
    oracle's cheapest of them; the route cost it returns is the oracle's."""
    from jaxga.search import eject

    monkeypatch.setattr(eject, "PRICED", 16)
    policy, rng = "wait", np.random.default_rng(9)
    insert = jax.jit(jax.vmap(lambda r, node, inst: eject.cheapest_insertion(
        r, route_costs(r, inst, policy), node, jnp.ones(MAX_ROUTES + 1, bool),
        jnp.zeros(MAX_ROUTES + 1, bool), inst, policy), in_axes=(0, 0, None)))
    scenario = scenarios["factory20-open"]
    for distances, params, inst, routes in _solutions(scenario, policy, rng):
        nodes = rng.integers(1, 21, len(routes))
        taken = np.where(routes == nodes[:, None, None], 0, routes)
        taken = np.stack([[np.concatenate([r[r > 0], r[r == 0]]) for r in s] for s in taken])
        out_routes, out_costs = jax.tree.map(np.asarray, insert(
            jnp.asarray(taken), jnp.asarray(nodes, jnp.int32), inst))
        d = np.asarray(inst.distances)
        for before, after, costs, node in zip(taken, out_routes, out_costs, nodes):
            positions = [(q, j) for q in range(MAX_ROUTES + 1)
                         for j in range((before[q] > 0).sum() + 1) if (before[q] > 0).sum() < SLOTS]
            detour = [d[before[q, j - 1] if j else 0, node] + d[node, before[q, j]]
                      - d[before[q, j - 1] if j else 0, before[q, j]] for q, j in positions]
            shortlist = [positions[k] for k in np.argsort(detour, kind="stable")[:16]]

            def added(q, j):
                route = [int(x) for x in before[q] if x]
                return (route_oracle(distances, params, route[:j] + [int(node)] + route[j:],
                                     policy, scenario.node_ids)
                        - (route_oracle(distances, params, route, policy, scenario.node_ids)
                           if route else 0.0))

            (q,) = np.flatnonzero((after != before).any(axis=1))
            route = [int(x) for x in after[q] if x]
            j = route.index(int(node))
            assert (q, j) in shortlist
            assert costs[q] == pytest.approx(route_oracle(distances, params, route, policy,
                                                          scenario.node_ids), rel=3e-5, abs=1e-3)
            assert added(q, j) <= min(added(*p) for p in shortlist) + 1e-3
